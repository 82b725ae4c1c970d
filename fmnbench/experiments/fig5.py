"""Figure 5: efficiency and efficiency per edge (hop and Euclidean) vs r, over the trials of
the shared sweep (:mod:`fmnbench.experiments.sweep`)."""

from __future__ import annotations

from .sweepfig import run_sweep_figure

NAME = "fig5"


def run(out, config=None, quick=False, trials=None, seed=None, progress=True,
        max_trials=None, cache=None, executor=None, scenario=None) -> dict:
    return run_sweep_figure(NAME, out, config, quick, trials, seed, progress, max_trials, cache,
                            executor, scenario)

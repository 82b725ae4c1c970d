"""Figure 6: degree distributions at the connectivity threshold, energies and efficiency per
unit energy vs r, from the same trials as Figure 5 (the sweep is computed once: both figures
read the trials cached next to their output folders)."""

from __future__ import annotations

from .sweepfig import run_sweep_figure

NAME = "fig6"


def run(out, config=None, quick=False, trials=None, seed=None, progress=True,
        max_trials=None, cache=None, executor=None, scenario=None) -> dict:
    return run_sweep_figure(NAME, out, config, quick, trials, seed, progress, max_trials, cache,
                            executor, scenario)

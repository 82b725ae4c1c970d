"""The one map from a figure or study name to its compute and plot functions.

Each entry names a compute function in :mod:`fmnbench.experiments` (or the motion layer) that
writes arrays, a summary and provenance into an output folder, and a plot function in
:mod:`fmnbench.plots` that draws from those saved files only. Functions are named by dotted
paths and imported on use, so the CLI stays light until a command runs.

Adding a figure: a compute module, a plot module, a TOML in ``configs/`` and one line here.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from importlib import import_module
from pathlib import Path


def _load(path: str):
    module, _, name = path.partition(":")
    return getattr(import_module(module), name)


@dataclass(frozen=True)
class Entry:
    """A figure or study: ``compute`` and ``plot`` as ``"module:function"`` (plot may be None:
    a report without a figure)."""

    name: str
    compute: str
    plot: str | None
    description: str
    #: the optional keywords its compute function takes beyond config/quick/trials/seed/progress
    takes: frozenset = frozenset()

    def compute_fn(self):
        return _load(self.compute)

    def plot_fn(self):
        return None if self.plot is None else _load(self.plot)


SWEEP_OPTIONS = frozenset({"cache", "executor"})  # figures computed from the trial sweep


def _fig(n: int, what: str, takes=()) -> Entry:
    return Entry(f"fig{n}", f"fmnbench.experiments.fig{n}:run", f"fmnbench.plots.fig{n}:plot",
                 what, frozenset({"scenario", *takes}))


#: Targets of ``fmnbench reproduce`` (in the order ``all`` runs them).
FIGURES = {e.name: e for e in (
    _fig(1, "the toy scenario and its quad-tree"),
    _fig(2, "the scenario's FMN, nodes by betweenness"),
    _fig(3, "RGG(r) and RD(r) of the scenario"),
    _fig(4, "RG(r) and RFMN(r) of the scenario"),
    _fig(5, "efficiency and efficiency per edge vs r (trial sweep)", SWEEP_OPTIONS),
    _fig(6, "degrees, energies and efficiency per unit energy vs r (same sweep)", SWEEP_OPTIONS),
    _fig(7, "ours: link survival, lifetimes and predictability of each family in motion"),
    _fig(8, "ours: network integrity in motion, connectivity-keeping methods (UDG(R), lambda_2)"),
    Entry("topology", "fmnbench.experiments.topology:run", "fmnbench.plots.topology:plot",
          "ours: FMN variants against topology-control families (Pareto figure)",
          frozenset({"executor"})),
    Entry("claims", "fmnbench.experiments.claims:run", None,
          "every claim of the paper with numbers and a verdict (CLAIMS.md)",
          SWEEP_OPTIONS | {"sources"}),
)}

#: Studies with commands of their own (``fmnbench scale``, ``fmnbench motion``).
STUDIES = {e.name: e for e in (
    Entry("scale", "fmnbench.experiments.scale:run", "fmnbench.plots.scale:plot",
          "wall time of every stage against N"),
    Entry("motion", "fmnbench.motion.report:run_and_save", "fmnbench.plots.motion:plot",
          "robots descending the potential, the FMN rebuilt every step"),
    Entry("resilience", "fmnbench.experiments.resilience:run", "fmnbench.plots.resilience:plot",
          "R3 protection against <= F link failures on the local domains of every family"),
    Entry("wide_area", "fmnbench.experiments.wide_area_study:run",
          "fmnbench.plots.wide_area_study:plot",
          "end-to-end routing: hierarchical + R3 vs flat recompute vs GPSR, with failures"),
)}


def reproduce(name: str, out, announce=None, **options) -> dict:
    """Compute figure ``name`` into ``out``, then draw it from the saved data. ``options``:
    config, quick, trials, seed, progress, and where the figure takes them ``cache`` (the
    folder of the shared trial sweep: default ``<out>/cache``; figures of one sweep share it
    when given the same), ``executor`` (where the sweep's trials run, an
    :class:`fmnbench.core.executors.ExecutorSpec`) and ``scenario`` (a scenario name or TOML).
    ``cache`` and ``executor`` are ignored by figures without a sweep; a ``scenario`` for a
    figure that does not take one is an error; ``sources`` (claims: the folder of this run's
    other results) is ignored by the others. ``announce`` (a callable taking a line, e.g.
    the CLI's echo) hears when the drawing starts, a silent phase after the progress bars
    (fig8's GIF takes a while). Returns the compute result with ``figures`` (paths) and
    ``seconds``."""
    if name not in FIGURES:
        raise ValueError(f"unknown figure {name!r}; choose one of {', '.join(FIGURES)}, all")
    entry = FIGURES[name]
    for key in sorted({"cache", "executor", "scenario", "sources"} - entry.takes):
        if options.pop(key, None) is not None and key == "scenario":
            raise ValueError(f"--{key} does not apply to {name}")
    t0 = time.perf_counter()
    res = entry.compute_fn()(Path(out), **options)
    plot = entry.plot_fn()
    if plot is not None and announce is not None:
        announce(f"{name}: computed; drawing its figures from the saved data ...")
    res["figures"] = list(res.get("files", [])) + (plot(out) if plot is not None else [])
    res["seconds"] = time.perf_counter() - t0
    return res

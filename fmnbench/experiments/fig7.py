"""Figure 7 (ours): link survival, lifetimes, range violations and predictability of the FMN,
the stable FMN (several hystereses), Gabriel and Delaunay in motion, over seeded runs of the
toy scenario (:mod:`fmnbench.motion.link_dynamics`). Each run is cached (resumable); the
figure shows the first run's curves and the summary has every run's per-family means for the
dynamic claims."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.config import Field, at_least, in_open_unit, positive, resolve
from .common import load_study_config

NAME = "fig7"
SCHEMA = {
    "title": Field("str", ""),
    "scenario": Field("str", "scenario.toml"),
    "seed": Field("int", 20190410),
    "robots": Field("int", 1000, at_least(2)),
    "steps": Field("int", 100, at_least(2)),
    "runs": Field("int", 10, at_least(1)),
    "range_r": Field("float", 0.2, positive),
    "hystereses": Field("floats", [0.1, 0.25, 0.5]),
    "topology": Field("strs", []),
    "dt": Field("float", 0.02, positive),
    "eps": Field("float", 0.5e-3, in_open_unit),
    "quick": {"robots": Field("int", 150, at_least(2)), "steps": Field("int", 12, at_least(2)),
              "runs": Field("int", 2, at_least(1))},
    # the motion-kinds study (fmnbench.experiments.fig7_kinds); [] for none
    "kinds": Field("strs", ["drift", "converge", "crossing", "rotation", "breathing",
                            "pedestrians"],
                   choices=("drift", "converge", "crossing", "rotation", "breathing",
                            "pedestrians")),
    "kinds_h": Field("float", 0.25, positive),
}


def load_fig7_config(path=None, quick=False, seed=None, scenario=None) -> dict:
    from ..motion.scenario import scenario_path

    cfg, path = load_study_config(NAME, SCHEMA, path, quick, seed)
    cfg["scenario"] = str(scenario_path(scenario) if scenario is not None
                          else resolve(cfg["scenario"], path))
    return cfg


def _run(cfg: dict, families, run: int) -> dict:
    from ..core.seeds import rng
    from ..motion.link_dynamics import track
    from ..motion.scenario import load_scenario
    from ..motion.simulation import MotionParams

    scen = load_scenario(cfg["scenario"])
    robots = scen.sample_robots(cfg["robots"], rng(cfg["seed"], "motion_runs", run))
    params = MotionParams(dt=cfg["dt"], eps=cfg["eps"])
    return track(scen, robots, params, cfg["steps"], families, cfg["range_r"])


#: Why a quantity of the summary can be non-finite (written null, with a note).
NULL_REASONS = {"median_lifetime_": "no link ended in the run, so the Kaplan-Meier median "
                                    "lifetime lies beyond it"}


def run_means(data: dict, families) -> dict:
    """One number per family and quantity for a run: the means over its steps, the median
    lifetime, and the build time relative to the FMN's."""
    from ..motion.link_dynamics import PER_STEP

    out = {}
    for f in families:
        for q in PER_STEP:
            out[f"{q}_{f}"] = float(np.nanmean(data[f"{q}_{f}"]))
        out[f"median_lifetime_{f}"] = float(data[f"median_lifetime_{f}"])
    return out


def run(out, config=None, quick=False, trials=None, seed=None, progress=True,
        scenario=None) -> dict:
    from tqdm import tqdm

    from ..core.results import TrialStore, config_key, save_npz, write_json, write_provenance
    from ..motion.link_dynamics import family_names

    out = Path(out)
    cfg = load_fig7_config(config, quick, seed, scenario)
    if trials is not None:
        cfg["runs"] = int(trials)
    families = family_names(cfg["hystereses"], cfg["topology"])
    key = {k: v for k, v in cfg.items() if k not in ("runs", "quick", "title")}
    if not key["topology"]:  # the caches of runs without topology families keep their key
        del key["topology"]
    key["scenario"] = Path(cfg["scenario"]).read_text()
    store = TrialStore(out / "cache" / f"runs_{config_key(key)}", config_key(key))
    for i in tqdm(range(cfg["runs"]), desc=NAME, disable=not progress, unit="run"):
        if not store.done(i):
            store.save(i, **_run(cfg, families, i))
    runs = [store.load(i) for i in range(cfg["runs"])]
    save_npz(out / "dynamics.npz", **runs[0])
    means = [run_means(r, families) for r in runs]
    summary = {"families": list(families), "runs": cfg["runs"], "robots": cfg["robots"],
               "steps": cfg["steps"], "range_r": cfg["range_r"], "dt": cfg["dt"],
               "per_run_means": means,
               "mean_over_runs": {k: float(np.mean([m[k] for m in means])) for k in means[0]}}
    if cfg["kinds"]:
        from .fig7_kinds import paired_kinds, run_kinds

        summary["kinds_h"] = cfg["kinds_h"]
        summary["kinds"] = paired_kinds(run_kinds(cfg, out, progress), cfg["kinds_h"],
                                        cfg["seed"])
    write_json(out / "summary.json", summary, NULL_REASONS)
    write_provenance(out, config=cfg, seed=cfg["seed"], figure=NAME, quick=bool(quick))
    return {"summary": summary}

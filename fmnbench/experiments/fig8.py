"""Figure 8 (ours): network integrity in motion, the paper's Remarks on potentials that keep
connectivity (:mod:`fmnbench.motion.keep_connected`).

For each seeded run and scenario, every method starts from the same robots (paired runs); per
step it records whether UDG(R) is connected, lambda_2, robots cut off from the largest
component, the at-goal fraction, the robots' mean path length and the step cost (FMM + tree +
FMN + the method's own work). Each (run, scenario) is cached (resumable). The summary has one
number per run, scenario and method for the connectivity claims; the first run's trajectories
of the ``gif_scenario`` are kept for the animation.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.config import Field, at_least, in_open_unit, positive, resolve
from .common import load_study_config

NAME = "fig8"
METHODS = ("none", "tether", "ji-egerstedt", "lambda2")
#: Per-step series stored for each method (record columns of :mod:`fmnbench.motion.recording`).
SERIES = ("udg_connected", "lambda2", "udg_cut_off", "at_goal_fraction", "path_length_mean",
          "step_s", "keep_s", "rfmn_connected")
SCHEMA = {
    "title": Field("str", ""),
    "scenarios": Field("strs", ["scenario.toml", "scenario_split.toml"]),
    "methods": Field("strs", list(METHODS), choices=METHODS),
    "seed": Field("int", 20190411),
    "robots": Field("int", 1000, at_least(2)),
    "steps": Field("int", 100, at_least(2)),
    "runs": Field("int", 10, at_least(1)),
    "range": Field("float", 0.2, positive),
    "dt": Field("float", 0.02, positive),
    "eps": Field("float", 0.5e-3, in_open_unit),
    "keep_gain": Field("float", 0.05, positive),
    "keep_margin": Field("float", 0.1, in_open_unit),
    "keep_links": Field("str", "rfmn", choices=("rfmn", "msf")),
    "keep_taut": Field("float", 0.5, lambda x: None if 0 <= x < 1 else
                       f"must be in [0, 1); got {x}"),
    "lambda2_eps": Field("float", 0.01, positive),
    "gif_scenario": Field("int", 1, at_least(0)),
    "quick": {"robots": Field("int", 100, at_least(2)), "steps": Field("int", 12, at_least(2)),
              "runs": Field("int", 2, at_least(1)), "range": Field("float", 0.5, positive)},
}


def load_fig8_config(path=None, quick=False, seed=None) -> dict:
    cfg, path = load_study_config(NAME, SCHEMA, path, quick, seed)
    cfg["scenario_paths"] = [str(resolve(s, path)) for s in cfg["scenarios"]]
    if cfg["gif_scenario"] >= len(cfg["scenarios"]):
        raise ValueError(f"gif_scenario must index scenarios (0..{len(cfg['scenarios']) - 1}); "
                         f"got {cfg['gif_scenario']}")
    return cfg


def _keep(cfg: dict, method: str):
    from ..motion.keep_connected import KeepParams

    return KeepParams(method=method, range=cfg["range"], gain=cfg["keep_gain"],
                      margin=cfg["keep_margin"], links=cfg["keep_links"],
                      lambda2_eps=cfg["lambda2_eps"], taut=cfg["keep_taut"])


def _run(cfg: dict, run: int, s: int) -> dict:
    """Every method on run ``run`` of scenario ``s``: the per-step series of each."""
    from ..core.seeds import rng
    from ..motion.recording import run_motion
    from ..motion.scenario import load_scenario
    from ..motion.simulation import MotionParams

    scen = load_scenario(cfg["scenario_paths"][s])
    # fig8's runs: trials run * n_scenarios + s of the motion-runs stream (its own root seed)
    trial = run * len(cfg["scenarios"]) + s
    robots = scen.sample_robots(cfg["robots"], rng(cfg["seed"], "motion_runs", trial))
    params = MotionParams(dt=cfg["dt"], eps=cfg["eps"])
    keep_frames = run == 0 and s == cfg["gif_scenario"]
    out = {"robots0": robots}
    for m in cfg["methods"]:
        frames = []
        # hop efficiency is not used here: the smallest source sample keeps it cheap
        res = run_motion(scen, robots, params, steps=cfg["steps"], keep=_keep(cfg, m),
                         efficiency_exact_max=0, efficiency_sources=2,
                         on_record=_frame_keeper(frames) if keep_frames else None)
        for q in SERIES:
            out[f"{q}__{m}"] = np.array([r[q] for r in res.records], dtype=np.float64)
        if keep_frames:
            out[f"positions__{m}"] = np.stack(frames)
    return out


def _frame_keeper(frames: list):
    def keep(rec, res):
        frames.append(res.positions.astype(np.float32))
    return keep


def run_numbers(data: dict, methods) -> dict:
    """One number per method and quantity for a run of a scenario."""
    out = {}
    for m in methods:
        conn = data[f"udg_connected__{m}"]
        out[m] = {
            "connected_fraction": float(conn.mean()),
            "always_connected": bool(conn.all()),
            "max_cut_off": float(data[f"udg_cut_off__{m}"].max()),
            "mean_lambda2": float(np.mean(data[f"lambda2__{m}"])),
            "final_at_goal": float(data[f"at_goal_fraction__{m}"][-1]),
            "mean_at_goal": float(np.mean(data[f"at_goal_fraction__{m}"])),
            "path_length": float(data[f"path_length_mean__{m}"][-1]),
            "median_step_s": float(np.median(data[f"step_s__{m}"][1:])),
            "median_keep_s": float(np.median(data[f"keep_s__{m}"][1:])),
        }
    return out


def run(out, config=None, quick=False, trials=None, seed=None, progress=True,
        scenario=None) -> dict:
    from tqdm import tqdm

    from ..core.results import TrialStore, config_key, save_npz, write_json, write_provenance

    out = Path(out)
    if scenario is not None:
        raise ValueError("fig8 runs the scenarios of its config (scenarios = [...])")
    cfg = load_fig8_config(config, quick, seed)
    if trials is not None:
        cfg["runs"] = int(trials)
    key = {k: v for k, v in cfg.items()
           if k not in ("runs", "quick", "title", "scenarios", "scenario_paths")}
    key["scenario_texts"] = [Path(p).read_text() for p in cfg["scenario_paths"]]
    store = TrialStore(out / "cache" / f"runs_{config_key(key)}", config_key(key))
    n_s = len(cfg["scenarios"])
    jobs = [(i, s) for i in range(cfg["runs"]) for s in range(n_s)]
    for i, s in tqdm(jobs, desc=NAME, disable=not progress, unit="run"):
        if not store.done(i * n_s + s):
            store.save(i * n_s + s, **_run(cfg, i, s))
    names, per_run, series = [], [], {}
    for s, path in enumerate(cfg["scenario_paths"]):
        from ..motion.scenario import load_scenario

        names.append(load_scenario(path).name)
        runs = [store.load(i * n_s + s) for i in range(cfg["runs"])]
        per_run.append([run_numbers(r, cfg["methods"]) for r in runs])
        for m in cfg["methods"]:
            for q in SERIES:
                series[f"{q}__{m}__{s}"] = np.stack([r[f"{q}__{m}"] for r in runs])
        if s == cfg["gif_scenario"]:
            gif = {f"positions__{m}": runs[0][f"positions__{m}"] for m in cfg["methods"]}
            scen = load_scenario(path)
            save_npz(out / "animation.npz", **gif, charges_xy=scen.charges_xy,
                     is_goal=scen.is_goal, bounds=np.asarray(scen.bounds, dtype=np.float64))
    save_npz(out / "connectivity.npz", **series)
    summary = {"methods": list(cfg["methods"]), "scenarios": names, "runs": cfg["runs"],
               "robots": cfg["robots"], "steps": cfg["steps"], "range": cfg["range"],
               "dt": cfg["dt"], "keep_gain": cfg["keep_gain"], "keep_links": cfg["keep_links"],
               "gif_scenario": cfg["gif_scenario"], "per_run": per_run}
    write_json(out / "summary.json", summary)
    write_provenance(out, config=cfg, seed=cfg["seed"], figure=NAME, quick=bool(quick))
    return {"summary": summary}

"""A motion run as ``fmnbench motion`` runs it: config → run → saved arrays, summary, provenance.

:func:`run_and_save` writes to its output folder everything the motion figures are drawn from
(:mod:`fmnbench.plots.motion` reads only these files):

* ``trajectories.npz``: recorded positions/frozen flags, the final state and the charges;
* ``frames.npz``: the FMN of every animated configuration (edges and kinds);
* ``scene.npz``: charges, goal flags, the arena and the potential on a grid (contours);
* ``metrics.csv`` (per-step records), ``summary.json``, ``provenance.json``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..core.results import save_npz, write_json, write_provenance
from .recording import animation_steps, record_steps, run_motion, write_records_csv
from .scenario import Scenario, load_scenario, scenario_robots
from .simulation import MotionParams

#: Above this many robots the animation shows no edges (and none are kept for it).
ANIMATION_EDGES_MAX = 5000
GRID_POINTS = 160


def run_summary(run, cfg: dict, wall: float) -> dict:
    """The JSON summary of a finished :class:`fmnbench.motion.recording.MotionRun`."""
    totals = dict(run.totals)
    n_eval = max(totals["steps"], 1)
    last = run.records[-1]
    summary = {
        "n_robots": cfg["robots"], "steps": cfg["steps"], "evaluated_configurations": n_eval,
        "wall_s": wall,
        "mean_stage_s": {k: totals[k] / n_eval for k in ("fmm", "tree", "fmn", "gabriel")},
        "mean_step_s": (totals["fmm"] + totals["tree"] + totals["fmn"]) / n_eval,
        # the first step includes Taichi JIT compilation (or cache loading): reported apart
        "first_step_s": run.step_seconds[0],
        "median_warm_step_s": (float(np.median(run.step_seconds[1:]))
                               if len(run.step_seconds) > 1 else None),
        "median_warm_gabriel_s": (float(np.median(run.gabriel_seconds[1:]))
                                  if len(run.gabriel_seconds) > 1 else None),
        "final_at_goal_fraction": last["at_goal_fraction"],
        "final_efficiency_hop": last["efficiency_hop"],
        "final_efficiency_hop_se": last["efficiency_hop_se"],
        "efficiency": ("exact" if run.sample is None else
                       f"estimate from a fixed sample of {len(run.sample)} sources on every "
                       f"{cfg['efficiency_every']}-th recorded step and the last"),
        "min_robot_distance_over_run": min(r["min_robot_distance"] for r in run.records),
        "totals_s": totals,
    }
    if cfg.get("range", 0) > 0:
        summary["range"] = range_summary(run.records, cfg["keep_connected"])
    if cfg["baseline"] == "gabriel":
        rebuild = totals["tree"] + totals["fmn"]
        summary["gabriel_over_fmn_rebuild"] = (totals["gabriel"] / totals["fmn"]
                                               if totals["fmn"] > 0 else None)
        summary["gabriel_over_tree_plus_fmn_rebuild"] = (totals["gabriel"] / rebuild
                                                         if rebuild > 0 else None)
    return summary


def range_summary(records, method: str) -> dict:
    """Radio-range summary of a run's records: fraction of recorded configurations with UDG(R)
    connected, worst cut-off count, lambda_2 at the start, minimum and end."""
    conn = [r["udg_connected"] for r in records]
    lam = [r["lambda2"] for r in records]
    return {"keep_connected": method, "udg_connected_fraction": float(np.mean(conn)),
            "max_cut_off": int(max(r["udg_cut_off"] for r in records)),
            "rfmn_connected_fraction": float(np.mean([r["rfmn_connected"] for r in records])),
            "lambda2_first": lam[0], "lambda2_min": float(min(lam)), "lambda2_last": lam[-1],
            "mean_keep_s": float(np.mean([r["keep_s"] for r in records])),
            "path_length_mean": records[-1]["path_length_mean"]}


def save_scene(path: Path, scenario: Scenario, positions, eps: float) -> Path:
    """Charges, goal flags, arena and the potential on a grid (the arena, or the robots' box)."""
    if scenario.bounds is not None:
        lo, hi = scenario.bounds
    else:
        lo, hi = float(np.min(positions)), float(np.max(positions))
        pad = 0.05 * max(hi - lo, 1e-9)
        lo, hi = lo - pad, hi + pad
    xs = np.linspace(lo, hi, GRID_POINTS)
    gx, gy = np.meshgrid(xs, xs)
    phi = scenario.phi(np.column_stack([gx.ravel(), gy.ravel()]), eps=eps)
    save_npz(path, charges_xy=scenario.charges_xy, charges_q=scenario.charges_q,
                        is_goal=scenario.is_goal, bounds=np.array([lo, hi]), grid_x=xs,
                        grid_y=xs, grid_phi=phi.reshape(gx.shape), name=np.str_(scenario.name))
    return path


def run_and_save(cfg: dict, out, progress=None) -> dict:
    """Run the motion config ``cfg`` (from :func:`fmnbench.motion.load_motion_config`) and save
    its data in ``out``; returns the summary. ``progress``: a tqdm-like bar."""

    out = Path(out)
    params = MotionParams.from_config(cfg)
    scenario = load_scenario(cfg["scenario_path"])
    x0 = scenario_robots(scenario, cfg["seed"], cfg["robots"])
    frames = animation_steps(record_steps(cfg["steps"], cfg["record_every"]),
                             cfg["animation_frames"])
    keep = None
    if cfg.get("range", 0) > 0:
        from .keep_connected import KeepParams

        keep = KeepParams.from_config(cfg)
    t0 = time.perf_counter()
    run = run_motion(scenario, x0, params, steps=cfg["steps"], record_every=cfg["record_every"],
                     seed=cfg["seed"], baseline=cfg["baseline"],
                     efficiency_exact_max=cfg["efficiency_exact_max"],
                     efficiency_sources=cfg["efficiency_sources"],
                     efficiency_every=cfg["efficiency_every"], trajectory_dir=out,
                     progress=progress, trajectory_dtype=cfg["trajectory_dtype"],
                     graph_steps=frames if cfg["robots"] <= ANIMATION_EDGES_MAX else (),
                     keep=keep)
    wall = time.perf_counter() - t0
    write_records_csv(out / "metrics.csv", run.records)
    # the final configuration's graph, for the final frame
    save_npz(out / "final_graph.npz", **run.last.graph.to_arrays("fmn"),
                        positions=run.last.positions, frozen=run.simulation.frozen,
                        step=np.int64(cfg["steps"]))
    save_scene(out / "scene.npz", scenario, run.last.positions, eps=0.5e-6)
    summary = run_summary(run, cfg, wall)
    summary["title"] = (f"{scenario.name}: N={cfg['robots']}, {cfg['mode']}, dt={cfg['dt']}"
                        + (", robots repel" if cfg["robots_repel"] else "")
                        + (f", stable FMN (h={cfg['hysteresis']:g})" if cfg["hysteresis"] > 0
                           else ""))
    summary["animation_steps"] = frames.tolist()
    write_json(out / "summary.json", summary,
               {"min_robot_distance": "fewer than two robots, so there is no pair"})
    write_provenance(out, config=cfg, seed=cfg["seed"], stage="motion")
    return summary

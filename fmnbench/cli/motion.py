"""``fmnbench motion``: robots in the scenario potential, the FMN rebuilt every step."""

from __future__ import annotations

import click


@click.command()
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="Motion TOML (default: configs/motion.toml).")
@click.option("--robots", type=int, default=None, help="Number of robots N.")
@click.option("--steps", type=int, default=None, help="Number of time steps.")
@click.option("--dt", type=float, default=None, help="Time step.")
@click.option("--seed", type=int, default=None, help="Root seed.")
@click.option("--baseline", type=click.Choice(["none", "gabriel"]), default=None,
              help="Also rebuild Delaunay+Gabriel each step (rebuild time, edge survival).")
@click.option("--record-every", type=int, default=None,
              help="Record metrics / trajectory frames every k-th step.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="results/motion",
              show_default=True, help="Output folder.")
@click.option("--no-plots", is_flag=True, default=False, help="Skip figures and animation.")
@click.option("--no-progress", is_flag=True, default=False, help="No progress bar.")
def motion(config_path, robots, steps, dt, seed, baseline, record_every, out_dir, no_plots,
           no_progress):
    """Move robots along -grad(phi) of the scenario's goals and obstacles (FMM forces), rebuild
    the FMN from the FMM's quad-tree each step, and record network metrics over time.

    Writes to --out: trajectories.npz (streamed to disk during the run), metrics.csv,
    summary.json, metrics_over_time.png/.pdf, final_frame.png/.pdf, motion.gif (and .mp4 when
    ffmpeg exists), provenance.json.
    """
    import time

    import numpy as np
    from tqdm import tqdm

    from fmnbench import motion as M
    from fmnbench import motion_run as R
    from fmnbench.results import results_dir, write_json, write_provenance
    from fmnbench.scenario import load_scenario, scenario_robots

    # Validate everything (ValueError -> one-line "Error: ...", exit code 2) before any output.
    if dt is not None and not dt > 0:
        raise ValueError(f"--dt must be > 0; got {dt}")
    if steps is not None and steps < 1:
        raise ValueError(f"--steps must be >= 1; got {steps}")
    if robots is not None and robots < 1:
        raise ValueError(f"--robots must be >= 1; got {robots}")
    if record_every is not None and record_every < 1:
        raise ValueError(f"--record-every must be >= 1; got {record_every}")
    cfg = M.load_motion_config(config_path, robots=robots, steps=steps, dt=dt, seed=seed,
                               baseline=baseline, record_every=record_every)
    params = M.MotionParams.from_config(cfg)
    scenario = load_scenario(cfg["scenario_path"])
    ambient = M.Ambient.from_scenario(scenario)
    x0 = scenario_robots(scenario, cfg["seed"], cfg["robots"])
    out = results_dir(out_dir, "motion")

    t0 = time.perf_counter()
    bar = tqdm(total=cfg["steps"] + 1, unit="step", desc=f"motion N={cfg['robots']}",
               disable=no_progress, mininterval=0.5)
    try:
        run = R.run_motion(ambient, x0, params, steps=cfg["steps"],
                           record_every=cfg["record_every"], seed=cfg["seed"],
                           baseline=cfg["baseline"],
                           efficiency_exact_max=cfg["efficiency_exact_max"],
                           efficiency_sources=cfg["efficiency_sources"],
                           trajectory_dir=out, progress=bar)
    finally:
        bar.close()
    wall = time.perf_counter() - t0
    R.write_records_csv(out / "metrics.csv", run.records)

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
                       f"estimate from a fixed sample of {len(run.sample)} sources"),
        "min_robot_distance_over_run": min(r["min_robot_distance"] for r in run.records),
        "totals_s": totals,
    }
    if cfg["baseline"] == "gabriel":
        summary["gabriel_over_fmn_rebuild"] = (totals["gabriel"] / totals["fmn"]
                                               if totals["fmn"] > 0 else None)
        summary["gabriel_over_tree_plus_fmn_rebuild"] = (
            totals["gabriel"] / (totals["tree"] + totals["fmn"])
            if totals["tree"] + totals["fmn"] > 0 else None)
    write_json(out / "summary.json", summary)
    write_provenance(out, config=cfg, seed=cfg["seed"], stage="motion")

    written = ["trajectories.npz", "metrics.csv", "summary.json", "provenance.json"]
    if not no_plots:
        from fmnbench.plots import motion as P

        title = (f"{scenario.name}: N={cfg['robots']}, {cfg['mode']}, dt={cfg['dt']}"
                 + (", robots repel" if cfg["robots_repel"] else ""))
        grid = P.potential_grid(ambient)
        P.plot_metrics(run.records, out / "metrics_over_time", title=title)
        P.plot_final_frame(ambient, run.last.positions, run.simulation.frozen, run.last.graph,
                           out / "final_frame", title=f"{title}: step {cfg['steps']}", grid=grid)
        written += ["metrics_over_time.png/.pdf", "final_frame.png/.pdf"]
        if cfg["animation_frames"] > 0:
            files = P.animate(ambient, run.trajectory, out / "motion.gif",
                              max_frames=cfg["animation_frames"], eps=cfg["eps"], grid=grid)
            written += [str(__import__("pathlib").Path(f).name) for f in files]
    click.echo(
        f"motion: N={cfg['robots']}, {cfg['steps']} steps in {wall:.1f} s; first step "
        f"{summary['first_step_s']:.2f} s (compile), mean step "
        f"{summary['mean_step_s'] * 1e3:.1f} ms (FMM {summary['mean_stage_s']['fmm'] * 1e3:.1f}, "
        f"tree {summary['mean_stage_s']['tree'] * 1e3:.1f}, "
        f"FMN {summary['mean_stage_s']['fmn'] * 1e3:.1f})"
        + (f", Delaunay+Gabriel {summary['mean_stage_s']['gabriel'] * 1e3:.1f} ms"
           if cfg["baseline"] == "gabriel" else "")
        + (f"; warm medians: step {summary['median_warm_step_s'] * 1e3:.1f} ms"
           if summary["median_warm_step_s"] is not None else "")
        + f"; {last['at_goal_fraction']:.1%} at goals; wrote {out}: {', '.join(written)}")

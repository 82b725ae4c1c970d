"""``fmnbench motion``: robots in the scenario potential, the FMN rebuilt every step."""

from __future__ import annotations

from pathlib import Path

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
@click.option("--stable", "hysteresis", type=float, default=None, metavar="H",
              help="Rebuild the stable FMN with hysteresis H, from 0 to 1 (0.25 is the tuned "
                   "value), instead of the paper's FMN each step (default from the config: "
                   "0, off).")
@click.option("--range", "radio_range", type=float, default=None, metavar="R",
              help="Radio range R: record UDG(R) connectivity, lambda_2, robots cut off and "
                   "RFMN(R) connectivity each recorded step (default from the config: 0, off).")
@click.option("--keep-connected", type=click.Choice(["none", "tether", "ji-egerstedt", "lambda2"]),
              default=None, help="Connectivity keeping (needs --range): tether (harmonic link "
                                 "charges in the FMM), ji-egerstedt, lambda2 (centralised), none.")
@click.option("--record-every", type=int, default=None,
              help="Record metrics / trajectory frames every k-th step (default 1). A recorded "
                   "step adds edge lengths and churn (one pass over the edges), the closest "
                   "pair and a frame streamed into trajectories.npz: about 0.12 of a step at "
                   "1e5 robots, 0.22 at 1e6; a step not recorded costs the step and the "
                   "dynamics' update only.")
@click.option("--efficiency-sources", type=int, default=None, metavar="M",
              help="Above efficiency_exact_max (5000) robots, the hop efficiency is estimated "
                   "from M fixed sources (default 48), one BFS of the FMN each: about 0.03-0.06 "
                   "of a step per source on 2 threads.")
@click.option("--efficiency-every", type=int, default=None, metavar="K",
              help="Estimate it on every K-th recorded step and the last (default 16; the "
                   "others get NaN): the defaults add about 3 sources, 0.1-0.15 of a step, "
                   "per step. The exact efficiency (up to 5000 robots) is on every recorded "
                   "step.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="results/motion",
              show_default=True, help="Output folder.")
@click.option("--no-plots", is_flag=True, default=False, help="Skip figures and animation.")
@click.option("--no-progress", is_flag=True, default=False, help="No progress bar.")
def motion(config_path, robots, steps, dt, seed, baseline, hysteresis, radio_range,
           keep_connected, record_every, efficiency_sources, efficiency_every, out_dir,
           no_plots, no_progress):
    """Move robots along -grad(phi) of the scenario's goals and obstacles (FMM forces), rebuild
    the FMN from the FMM's quad-tree each step, and record network metrics over time.

    Writes to --out: trajectories.npz (streamed to disk during the run), metrics.csv,
    summary.json, metrics_over_time.png/.pdf, final_frame.png/.pdf, motion.gif (and .mp4 when
    ffmpeg exists), provenance.json.
    """
    from tqdm import tqdm

    from fmnbench.core.results import results_dir
    from fmnbench.motion.simulation import load_motion_config
    from fmnbench.registry import STUDIES

    study = STUDIES["motion"]

    # One validation path (the motion schema) for the file and the options, before any output.
    cfg = load_motion_config(config_path, robots=robots, steps=steps, dt=dt, seed=seed,
                             baseline=baseline, record_every=record_every,
                             efficiency_sources=efficiency_sources,
                             efficiency_every=efficiency_every, hysteresis=hysteresis,
                             range=radio_range, keep_connected=keep_connected)
    out = results_dir(out_dir, "motion")
    bar = tqdm(total=cfg["steps"] + 1, unit="step", desc=f"motion N={cfg['robots']}",
               disable=no_progress, mininterval=0.5)
    try:
        summary = study.compute_fn()(cfg, out, progress=bar)
    finally:
        bar.close()
    written = ["trajectories.npz", "metrics.csv", "summary.json", "provenance.json"]
    if not no_plots:
        # the figures and the GIF take a while after the progress bar: say what runs
        frames = len(summary["animation_steps"])
        click.echo("writing figures and GIF (metrics_over_time, final_frame"
                   + (f", motion.gif of {frames} frames" if frames else "")
                   + "; --no-plots skips them) ...", err=True)
        written += sorted({Path(p).name for p in study.plot_fn()(out)})
    stage = summary["mean_stage_s"]
    click.echo(
        f"motion: N={cfg['robots']}, {cfg['steps']} steps in {summary['wall_s']:.1f} s; first "
        f"step {summary['first_step_s']:.2f} s (compile), mean step "
        f"{summary['mean_step_s'] * 1e3:.1f} ms (FMM {stage['fmm'] * 1e3:.1f}, "
        f"tree {stage['tree'] * 1e3:.1f}, FMN {stage['fmn'] * 1e3:.1f})"
        + (f", Delaunay+Gabriel {stage['gabriel'] * 1e3:.1f} ms"
           if cfg["baseline"] == "gabriel" else "")
        + (f"; warm medians: step {summary['median_warm_step_s'] * 1e3:.1f} ms"
           if summary["median_warm_step_s"] is not None else "")
        + f"; {summary['final_at_goal_fraction']:.1%} at goals"
        + (f"; UDG({cfg['range']:g}) connected at "
           f"{summary['range']['udg_connected_fraction']:.0%} of recorded steps "
           f"({cfg['keep_connected']}), at most {summary['range']['max_cut_off']} cut off"
           if "range" in summary else "")
        + f"; wrote {out}: "
        + ", ".join(written))

"""``fmnbench track``: the chosen network families on recorded trajectories."""

from __future__ import annotations

from pathlib import Path

import click


@click.command()
@click.argument("traj", type=click.Path(dir_okay=False))
@click.option("--format", "fmt", type=click.Choice(["auto", "text", "csv", "npz"]),
              default="auto", show_default=True,
              help="text: rows 'id frame x y ...' (whitespace or commas, # comments); csv: "
                   "with a header naming id, frame, x, y; npz: a .npz/.npy array frames x "
                   "agents x 2, NaN where absent. auto: from the suffix.")
@click.option("--columns", default=None, metavar="NAMES",
              help="The text columns in order, e.g. frame,id,x,y (other names: ignored "
                   "columns). Default: the header, else id,frame,x,y.")
@click.option("--scale", type=float, default=1.0, show_default=True,
              help="Multiply coordinates by this (units, e.g. 0.01 for cm to m).")
@click.option("--every", type=int, default=1, show_default=True,
              help="Process every K-th frame of those selected.")
@click.option("--frames", "frame_range", default=None, metavar="A:B",
              help="Only frames A <= frame < B (either may be empty).")
@click.option("--families", default="fmn,gabriel,delaunay", show_default=True,
              help="Comma-separated: fmn, fmn-paper, fmn-star, fmn-mst, fmn-gabriel, "
                   "fmn-edge, fmn-colleague, gabriel, delaunay; with --range: rgg, rfmn, rd, "
                   "rg.")
@click.option("--stable", type=float, default=None, metavar="H",
              help="Also the stable FMN with hysteresis H (0 < H <= 1; 0.25 is tuned), its "
                   "previous graph mapped by agent id.")
@click.option("--range", "range_r", type=float, default=None, metavar="R",
              help="Radio range: share of links longer than R, and the restricted families.")
@click.option("--eps", type=float, default=0.5e-3, show_default=True,
              help="FMM precision (sets the FMN leaf size).")
@click.option("--leaf-size", type=int, default=None, help="FMN leaf size (default: from eps).")
@click.option("--no-charges", is_flag=True, default=False,
              help="Ignore a trajectories.npz's ambient charges (by default they shape the "
                   "FMN's tree, as in fmnbench motion).")
@click.option("--animation-frames", type=int, default=60, show_default=True,
              help="Frames in the animation (0: none).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="results/track",
              show_default=True, help="Output folder.")
@click.option("--no-plots", is_flag=True, default=False, help="Skip figures and animation.")
@click.option("--workers", default="auto", show_default=True, metavar="N|auto",
              help="Cores for the plain families' frames (this process and N-1 worker "
                   "processes, one Taichi thread each; the stable FMN stays in order here). "
                   "auto: every usable core, or 1 when the 1-minute load average says the "
                   "machine is already busy. The files are the same for any N but for the "
                   "timing columns.")
def track(traj, fmt, columns, scale, every, frame_range, families, stable, range_r, eps,
          leaf_size, no_charges, animation_frames, out_dir, no_plots, workers):
    """Build every chosen network family on each frame of recorded trajectories TRAJ and
    follow its links by agent id (agents may enter and leave).

    Writes to --out: frames.csv (per frame and family), summary.json (per family:
    survival_mean, jaccard_mean, median_lifetime_frames, range_violation_mean, edges_mean,
    eff_per_edge_mean, build_s_median; notes on the input's handling), track.npz,
    track.png/.pdf (fig7's panels), track.gif, provenance.json.
    """
    from fmnbench.core.results import results_dir
    from fmnbench.motion.track_report import track_and_save

    if animation_frames < 0:
        raise ValueError(f"--animation-frames must be >= 0; got {animation_frames}")
    if leaf_size is not None and leaf_size < 1:
        raise ValueError(f"--leaf-size must be >= 1; got {leaf_size}")
    if not 0 < eps < 1:
        raise ValueError(f"--eps must lie in (0, 1); got {eps}")
    n_workers = _workers(workers)
    out = results_dir(out_dir, "track")

    def said(n):
        click.echo(f"track: the plain families' frames on {n + 1} processes (this one and {n} "
                   f"worker{'s' if n > 1 else ''}; results identical to --workers 1)", err=True)

    summary = track_and_save(traj, out, fmt=fmt, columns=columns, scale=scale, every=every,
                             frames=frame_range, families=families.split(","), stable=stable,
                             range_r=range_r, eps=eps, leaf_size=leaf_size,
                             use_charges=not no_charges,
                             animation_frames=0 if no_plots else animation_frames,
                             workers=n_workers, on_workers=said)
    written = ["frames.csv", "summary.json", "track.npz", "provenance.json"]
    if not no_plots:
        from fmnbench.plots.track import plot

        click.echo("writing figures" + (" and GIF (track, track.gif" if animation_frames
                                        else " (track") + "; --no-plots skips them) ...",
                   err=True)
        written += sorted({Path(p).name for p in plot(out)})
    for note, count in summary["notes"].items():
        click.echo(f"note: {note}: {count}", err=True)
    rate = summary["frames_per_s"]
    lines = [f"track: {summary['frames']} frames, {summary['agents_seen']} agents"
             + (f", {rate:.0f} frames/s" if rate else "")]
    for f, s in summary["per_family"].items():
        surv = s["survival_mean"]
        lines.append(f"  {f}: survival {surv:.3f}" if surv is not None else f"  {f}: survival -")
        lines[-1] += f", {s['edges_mean']:.0f} edges, build {s['build_s_median'] * 1e3:.2f} ms"
    click.echo("\n".join(lines))
    click.echo(f"wrote {out}: " + ", ".join(written))


def _workers(spec: str) -> int:
    """``--workers``: a whole number >= 1, or auto (:func:`auto_workers`)."""
    from fmnbench.core.executors import usable_cores
    from fmnbench.motion.track_workers import auto_workers

    if str(spec).strip().lower() == "auto":
        return auto_workers(usable_cores())
    try:
        n = int(spec)
    except ValueError:
        n = 0
    if n < 1:
        raise ValueError(f"--workers must be a whole number >= 1 or auto; got {spec!r}")
    return n

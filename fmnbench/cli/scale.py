"""``fmnbench scale``: time every stage against N, write CSV/JSON/provenance and a plot."""

from __future__ import annotations

from pathlib import Path

import click


@click.command()
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="TOML config (default: configs/scale.toml).")
@click.option("--n", "n_spec", type=str, default=None,
              help="'1e5': the ladder 1e3, 3e3, 1e4, 3e4, 1e5; or a comma list '1000,5000'.")
@click.option("--distribution", type=click.Choice(["uniform", "clusters", "scenario"]),
              default=None, help="Point distribution (default from the config: uniform).")
@click.option("--repeats", type=click.IntRange(min=1), default=None,
              help="Repeats per N (median reported).")
@click.option("--eps", type=float, default=None, help="FMM precision (default 0.5e-6).")
@click.option("--seed", type=int, default=None, help="Root seed.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="results/scale",
              show_default=True, help="Output folder.")
@click.option("--no-progress", is_flag=True, help="Hide the progress bar.")
def scale(config_path, n_spec, distribution, repeats, eps, seed, out_dir, no_progress):
    """Wall time vs N of tree, FMM, FMN, Delaunay, Gabriel, RGG, direct sum and pyfmmlib."""
    from fmnbench.core.results import results_dir
    from fmnbench.experiments.scale import load_scale_config
    from fmnbench.registry import STUDIES

    study = STUDIES["scale"]
    cfg = load_scale_config(config_path, n=n_spec, distribution=distribution, repeats=repeats,
                            eps=eps, seed=seed)
    from fmnbench.core.limits import estimate_text
    from fmnbench.experiments.scale import parse_n

    out_dir = results_dir(out_dir, "scale")  # checked before the work starts
    click.echo(estimate_text(max(parse_n(cfg["n"]))))  # parse_n refused what would not fit
    summary = study.compute_fn()(cfg, out_dir, progress=not no_progress)
    paths = [Path(p) for p in study.plot_fn()(out_dir)]
    cold = ", ".join(f"{k} {v:.3g} (warm {summary['warm_up_warm_s'][k]:.3g})"
                     for k, v in summary["cold_s"].items())
    click.echo(f"first call in this process (N={summary['warm_up_n']}): {cold} s")
    for r in summary["results"]:
        med = ", ".join(f"{k} {v:.3g}" for k, v in r["median_s"].items())
        click.echo(f"N={r['n']}: {med} s; FMM rel. err {r['fmm_rel_err']['gradient']:.1e}")
    for f in summary["fastest_peer"]:
        if f["gabriel_stage"] is not None:
            click.echo(f"N={f['n']}: fastest Delaunay {f['delaunay_stage']} "
                       f"{f['delaunay_s']:.3g} s, fastest Delaunay + Gabriel "
                       f"{f['gabriel_stage']} {f['gabriel_s']:.3g} s = "
                       f"{f['gabriel_over_tree_fmn']:.1f}x tree + FMN")
    click.echo(slopes_line(summary))
    for note in summary["notes"]:
        click.echo(f"note: {note}")
    click.echo(f"wrote {out_dir}/scale.csv, scale.json, {paths[0].name}, {paths[1].name}")


def slopes_line(summary) -> str:
    """The fitted slopes with the N range each was fitted over (one range said once when all
    share it), those that are not asymptotic marked * (the note says why)."""
    fits = summary["slope_fits"]

    def span(f):
        return f"N = {f['n_min']:g}-{f['n_max']:g}, {f['sizes']} sizes"

    spans = {span(f) for f in fits.values()}
    items = [f"{k} {f['slope']:.2f}{'' if f['asymptotic'] else '*'}"
             + ("" if len(spans) == 1 else f" ({span(f)})") for k, f in fits.items()]
    return "slopes" + (f" over {spans.pop()}" if len(spans) == 1 else "") + ": " + \
        ", ".join(items)

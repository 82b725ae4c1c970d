"""``fmnbench routing``: end-to-end routing over the whole swarm (hierarchical + R3, flat, GPSR)."""

from __future__ import annotations

import click


@click.command()
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="TOML config (default: configs/wide_area.toml).")
@click.option("--robots", type=str, default=None, help="Robots per trial (e.g. 1000 or 1e3).")
@click.option("--F", "F", type=str, default=None,
              help="Comma list of link failures per domain to protect against (1-3).")
@click.option("--domain-size", type=int, default=None,
              help="Most robots in a domain (a maximal quad-tree box).")
@click.option("--families", type=str, default=None,
              help="Comma list of FMN, FMN-star, D, G, RGG (default: all five).")
@click.option("--pairs", type=int, default=None, help="Source-target pairs (the demand).")
@click.option("--trials", type=int, default=None, help="Robot draws.")
@click.option("--seed", type=int, default=None, help="Root seed.")
@click.option("--workers", type=int, default=None,
              help="Processes for the (positions, family, F) evaluations (0: one per CPU; "
                   "the arrays are those of a serial run).")
@click.option("--quick", is_flag=True, help="A small run in seconds ([quick] of the config).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="results/routing",
              show_default=True, help="Output folder (resumes the trials cached there).")
@click.option("--no-progress", is_flag=True, help="Hide the progress bar.")
def routing(config_path, robots, F, domain_size, families, pairs, trials, seed, workers, quick,
            out_dir, no_progress):
    """Hierarchical routing over the local domains (R3 inside each) against flat shortest paths
    recomputed after failures and GPSR: delivery, stretch, MLU, state, reconfiguration time;
    CSV/JSON, figures, provenance."""
    from fmnbench.core.limits import parse_count
    from fmnbench.core.results import results_dir
    from fmnbench.experiments.wide_area_study import load_wide_area_config
    from fmnbench.registry import STUDIES

    if seed is not None and seed < 0:
        raise ValueError(f"--seed must be >= 0; got {seed}")
    n = None if robots is None else parse_count(robots, "--robots")
    cfg = load_wide_area_config(config_path, quick, robots=n, F=F, domain_size=domain_size,
                                families=families, pairs=pairs, trials=trials, seed=seed,
                                workers=workers)
    out = results_dir(out_dir, "routing")  # checked before the work starts
    study = STUDIES["wide_area"]
    s = study.compute_fn()(out, progress=not no_progress, cfg=cfg)
    click.echo("drawing the figures (delivery, stretch, state) ...", err=True)
    figures = study.plot_fn()(out)
    click.echo(f"{s['robots']} robots, {s['pairs']} pairs, F = {s['F']}, {s['seconds']:.1f} s")
    for fam, per_f in s["families"].items():
        for F_, rows in per_f.items():
            r = rows[0]
            click.echo(
                f"{fam} {F_}: delivered {r['delivered_min_after_failures']:.1%} (worst set), "
                f"hop stretch {r['hop_stretch_mean']:.3f}, state {r['state_mean']:.0f} vs "
                f"flat {r['flat_state']}, reconfig {r['reconfig_local_s_median'] * 1e3:.2f} ms"
                f"{_inter(r)} vs flat {r['flat_recompute_s_median'] * 1e3:.1f} ms; GPSR delivered "
                f"{r['gpsr_delivered_min']:.1%}, hop stretch {r['gpsr_hop_stretch_mean']:.2f}")
    click.echo(f"wrote {out}/wide_area.json, wide_area.csv, {len(figures)} figure files")


def _inter(r: dict) -> str:
    """The reconfiguration after one inter-domain link failure: median and max (ms)."""
    med, top = r.get("reconfig_inter_single_s_median"), r.get("reconfig_inter_single_s_max")
    if med is None:
        return ""
    return f" (one inter-domain link {med * 1e3:.2f} ms, max {top * 1e3:.2f})"

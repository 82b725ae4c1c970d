"""``fmnbench resilience``: R3 protection on the local domains of the FMN and the baselines."""

from __future__ import annotations

import click


@click.command()
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="TOML config (default: configs/resilience.toml).")
@click.option("--robots", type=str, default=None, help="Robots per trial (e.g. 1000 or 1e3).")
@click.option("--F", "F", type=int, default=None, help="Link failures to protect against (1-3).")
@click.option("--domain-size", type=int, default=None,
              help="Most robots in a domain (a maximal quad-tree box).")
@click.option("--families", type=str, default=None,
              help="Comma list of FMN, RD, RG, D, G (default: all five).")
@click.option("--trials", type=int, default=None, help="Robot draws (domain sets).")
@click.option("--seed", type=int, default=None, help="Root seed.")
@click.option("--quick", is_flag=True, help="A small run in seconds ([quick] of the config).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="results/resilience",
              show_default=True, help="Output folder (resumes the trials cached there).")
@click.option("--no-progress", is_flag=True, help="Hide the progress bar.")
def resilience(config_path, robots, F, domain_size, families, trials, seed, quick, out_dir,
               no_progress):
    """R3 (resilient routing reconfiguration) on (F+1)-connected local subgraphs: domains,
    edge connectivity, post-failure MLU, failover and LP times; CSV/JSON, figures, provenance."""
    from fmnbench.core.limits import parse_count
    from fmnbench.core.results import results_dir
    from fmnbench.experiments.resilience import load_resilience_config
    from fmnbench.registry import STUDIES

    if seed is not None and seed < 0:
        raise ValueError(f"--seed must be >= 0; got {seed}")
    n = None if robots is None else parse_count(robots, "--robots")
    cfg = load_resilience_config(config_path, quick, robots=n, F=F, domain_size=domain_size,
                                 families=families, trials=trials, seed=seed)
    out = results_dir(out_dir, "resilience")  # checked before the work starts
    study = STUDIES["resilience"]
    s = study.compute_fn()(out, progress=not no_progress, cfg=cfg)
    click.echo("drawing the figures (domains, connected, failures, timing) ...", err=True)
    figures = study.plot_fn()(out)
    n_dom = next(iter(s["families"].values()))["domains"]
    sizes = s["domain_sizes"]
    click.echo(f"{s['robots']} robots, F = {s['F']}, {n_dom} domains (sizes {sizes['min']}-"
               f"{sizes['max']}), {s['seconds']:.1f} s")
    for fam, row in s["families"].items():
        line = (f"{fam}: (F+1)-connected {row['fraction_connected_F' + str(s['F'])]:.0%} of "
                f"domains")
        for model in s["capacity_models"]:
            if model in row:
                m = row[model]
                opt = m["recompute_mlu_median"]
                opt = "-" if opt is None else f"{opt:.3g}"
                line += (f"; {model}: mu {m['mu_median']:.3g}, R3 MLU {m['r3_mlu_median']:.3g}"
                         f" vs optimum {opt}, reconfig "
                         f"{m['reconfig_seconds_median'] * 1e3:.2f} ms")
        click.echo(line)
    click.echo(f"wrote {out}/resilience.json, domains.csv, plans.csv, failures.csv, timing.csv,"
               f" {len(figures)} figure files")

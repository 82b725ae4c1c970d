"""``fmnbench reproduce FIG``: regenerate one of the paper's figures (or all, or the claims)."""

from __future__ import annotations

from pathlib import Path

import click

from .options import executor_options, make_executor
from .registry_help import RegistryHelpCommand


def _run_one(name, out, config, quick, trials, seed, progress, cache, executor, scenario,
             sources=None):
    from fmnbench.registry import reproduce as run

    res = run(name, out, cache=cache, executor=executor, scenario=scenario, config=config,
              quick=quick, trials=trials, seed=seed, progress=progress, sources=sources,
              announce=lambda line: click.echo(line, err=True))
    click.echo(f"{name}: {res['seconds']:.1f} s -> {out} "
               f"({', '.join(Path(f).name for f in res['figures'])})")
    return res


@click.command(cls=RegistryHelpCommand)
@click.argument("figure", metavar="FIG")
@click.option("--trials", type=int, default=None,
              help="Number of trials for the sweeps (fig5, fig6, claims); default from the config.")
@click.option("--seed", type=int, default=None, help="Root seed (default from the config).")
@click.option("--sources", type=click.Path(file_okay=False), default=None,
              help="claims: folder of this run's other results to read (its fig7/, fig8/, "
                   "topology/, resilience/, routing/, scale/; e.g. the --out of 'reproduce "
                   "all', which passes its own). A study missing there is computed into OUT at "
                   "the run's size; the current folder is never read.")
@click.option("--quick", is_flag=True, help="Small profile (few trials, N = 200, few r values).")
@click.option("--out", "out", type=click.Path(file_okay=False), default=None,
              help="Output folder (default results/FIG; for 'all': the parent, default results).")
@click.option("--config", type=click.Path(dir_okay=False), default=None,
              help="Config TOML (default configs/FIG.toml; not with 'all').")
@click.option("--cache", type=click.Path(file_okay=False), default=None,
              help="Folder of the trial sweep's saved trials, shared by fig5, fig6 and claims "
                   "(default: OUT/cache; for 'all': OUT/cache, one for every figure).")
@click.option("--scenario", default=None, metavar="NAME|TOML",
              help="Scenario of fig1-fig7: toy (default), dense (walls and disc of 5000 "
                   "charges), uniform (fig1-fig6: the toy's charges left out of the quad-tree, "
                   "as the claims' variants table's uniform cell) or a scenario TOML file.")
@click.option("--progress/--no-progress", default=True, show_default=True,
              help="Show a progress bar for the trials.")
@executor_options
def reproduce(figure, trials, seed, quick, out, config, cache, scenario, sources, progress,
              executor, workers, scheduler):
    """Reproduce FIG: one of {figures} or 'all' (every one, in this order).

    {figure_table}

    Each run writes PNG + PDF, raw data (CSV/NPZ) and provenance.json into its folder. The
    trials of fig5/fig6/claims are saved as they finish (under --cache), so an interrupted run
    resumes where it stopped, and identical runs on one folder share them safely.
    """
    from fmnbench.core.results import writable_dir
    from fmnbench.registry import FIGURES

    if figure not in (*FIGURES, "all"):
        raise ValueError(f"unknown figure {figure!r}; choose one of {', '.join(FIGURES)}, all")
    if trials is not None and trials < 1:
        raise ValueError(f"--trials must be >= 1; got {trials}")
    if seed is not None and seed < 0:
        raise ValueError(f"--seed must be >= 0; got {seed}")
    if config is not None and not Path(config).is_file():
        raise ValueError(f"--config: config file {config!r} does not exist")
    if sources is not None:
        if figure != "claims":
            raise ValueError(f"--sources applies to 'claims' only, not to {figure!r} ('all' "
                             "passes its --out to the claims itself)")
        if not Path(sources).is_dir():
            raise ValueError(f"--sources: folder {sources!r} does not exist")
    spec = make_executor(executor, workers, scheduler)
    if scenario is not None:
        from fmnbench.motion.scenario import READING_FIGURES, READINGS, scenario_choice

        scenario_choice(scenario)  # a clear error now rather than after other figures ran
        if figure in ("claims", "all"):
            raise ValueError(f"--scenario applies to fig1 ... fig7, not to {figure!r} (the "
                             "claims vary the scenario themselves)")
        if scenario in READINGS and figure not in READING_FIGURES:
            raise ValueError(f"--scenario {scenario} applies to {', '.join(READING_FIGURES)} "
                             f"only; {figure} puts the charges in the tree of its motion")
    # Check where the results go before any work starts.
    if figure == "all":
        if config is not None:
            raise ValueError("--config cannot be used with 'all' (each figure has its own)")
        root = writable_dir(out if out is not None else "results", "--out")
        cache = writable_dir(cache if cache is not None else root / "cache", "--cache")
        for name in FIGURES:  # the claims read the figures this run made (and scale/ etc.)
            _run_one(name, writable_dir(root / name, "--out"), None, quick, trials, seed,
                     progress, cache, spec, None, sources=root)
        return
    target = writable_dir(out if out is not None else Path("results") / figure, "--out")
    if cache is not None:
        cache = writable_dir(cache, "--cache")
    if figure == "claims":
        from fmnbench.experiments.common import missing_claim_sources

        missing = missing_claim_sources(sources)
        if missing:  # say so before a wait the user did not ask for
            size = "--quick size" if quick else "full size: tens of minutes on 2 cores"
            lacking = "--sources lacks" if sources else "no --sources gives"
            click.echo(f"note: the claims compute what {lacking}: "
                       f"{', '.join(missing)}, into {target}/<name> ({size}); "
                       "`reproduce all` or --sources DIR with those results avoid it", err=True)
    _run_one(figure, target, config, quick, trials, seed, progress, cache, spec, scenario,
             sources=sources)

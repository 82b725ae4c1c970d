"""``fmnbench graph``: build one graph family on a point set, write edges, metrics, a plot."""

from __future__ import annotations

import click

FAMILIES = ("fmn", "rfmn", "rgg", "delaunay", "rd", "gabriel", "rg")


@click.command()
@click.argument("points_file", required=False, type=click.Path(dir_okay=False))
@click.option("--random", "n_random", type=click.IntRange(min=0), default=None,
              help="Use N uniform random points in [-1,1]^2 instead of a file.")
@click.option("--seed", type=int, default=0, show_default=True, help="Root seed for --random.")
@click.option("--family", type=click.Choice(FAMILIES), default="fmn", show_default=True)
@click.option("--r", "radius", type=float, default=None,
              help="Radius for rgg / rd / rg / rfmn (default: the connectivity threshold).")
@click.option("--eps", type=float, default=0.5e-3, show_default=True, help="FMM precision.")
@click.option("--leaf-size", type=int, default=None, help="Leaf size (default: from eps).")
@click.option("--extra", "extra_file", type=click.Path(dir_okay=False), default=None,
              help="Extra (ambient) points that shape the tree but are not nodes.")
@click.option("--connect", type=click.Choice(["bridge", "paper"]), default="bridge",
              show_default=True, help="FMN connection rule.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="results/graph",
              show_default=True, help="Folder for edges.csv and metrics.json.")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), default=None,
              help="Draw the graph to this PNG (a PDF is written beside it).")
def graph(points_file, n_random, seed, family, radius, eps, leaf_size, extra_file, connect,
          out_dir, plot_path):
    """Build a graph (FMN, RGG, Delaunay, Gabriel or a restriction) and report its metrics."""
    import numpy as np

    import fmnbench as fb
    from fmnbench.io import load_points
    from fmnbench.results import results_dir, write_json, write_provenance

    if (points_file is None) == (n_random is None):
        raise click.UsageError("give either a POINTS_FILE or --random N")
    if points_file is not None:
        points = load_points(points_file)
    else:
        rng = np.random.default_rng(np.random.SeedSequence(seed))
        points = rng.uniform(-1.0, 1.0, size=(n_random, 2))
    extra = load_points(extra_file, "extra points") if extra_file else None
    if radius is None and family in ("rgg", "rd", "rg", "rfmn"):
        radius = fb.connectivity_threshold(points)
    tree = None
    if family in ("fmn", "rfmn"):
        g = fb.fmn(points, eps=eps, leaf_size=leaf_size, extra_points=extra, connect=connect)
        tree = g.meta["tree"]
    elif family == "rgg":
        g = fb.rgg(points, radius)
    elif family in ("delaunay", "rd"):
        g = fb.delaunay(points)
    else:
        g = fb.gabriel(points)
    if family in ("rd", "rg", "rfmn"):
        g = fb.restrict(g, radius)

    out = results_dir(out_dir, "graph")
    header = "i,j,length" + (",kind" if g.kinds is not None else "")
    with open(out / "edges.csv", "w") as fh:
        fh.write(header + "\n")
        names = g.kind_names()
        for idx, ((i, j), length) in enumerate(zip(g.edges.tolist(), g.lengths().tolist())):
            fh.write(f"{i},{j},{length:.17g}" + (f",{names[idx]}" if names else "") + "\n")
    metrics = fb.summary(g)
    metrics.update(family=family, r=radius)
    if tree is not None:
        metrics["tree"] = tree.summary()
        metrics["components_paper"] = g.meta["components_paper"]
    write_json(out / "metrics.json", metrics)
    write_provenance(out, config=dict(family=family, r=radius, eps=eps, leaf_size=leaf_size,
                                      connect=connect, points=points_file, random=n_random),
                     seed=seed)
    click.echo(f"{g.name}: {g.n_nodes} nodes, {g.n_edges} edges, "
               f"{metrics['components']} component(s); wrote {out}/edges.csv, metrics.json")
    if plot_path:
        from fmnbench.plots.drawing import draw_graph
        from fmnbench.plots.style import save_figure, use_agg

        plt = use_agg()

        fig, ax = plt.subplots(figsize=(7, 7))
        title = f"{g.name}: N={g.n_nodes}, {g.n_edges} edges"
        draw_graph(ax, g, tree=tree, title=title)
        stem = plot_path[:-4] if plot_path.lower().endswith(".png") else plot_path
        paths = save_figure(fig, stem)
        click.echo("plot: " + ", ".join(paths))

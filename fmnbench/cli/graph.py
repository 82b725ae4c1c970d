"""``fmnbench graph``: build one graph family on a point set, write edges, metrics, a plot."""

from __future__ import annotations

import click

FAMILIES = ("fmn", "rfmn", "rgg", "delaunay", "rd", "gabriel", "rg")


RADIUS_FAMILIES = ("rgg", "rd", "rg", "rfmn")

# topology control (fmnbench.graphs.topology_families.TOPOLOGY, spelled out so that this module
# imports only click): --r is their radio range, unlimited when left out except for the last
# three, which default to the connectivity threshold
TOPOLOGY = ("emst", "rng", "beta", "xtc", "yao", "theta", "knn", "mknn", "lmst", "lmst-i",
            "cbtc")
FAMILIES = FAMILIES + TOPOLOGY
RADIUS_FAMILIES = RADIUS_FAMILIES + TOPOLOGY


@click.command()
@click.argument("points_file", required=False, type=click.Path(dir_okay=False))
@click.option("--random", "n_random", type=str, default=None,
              help="Use N uniform random points in [-1,1]^2 instead of a file (1000 or 1e3).")
@click.option("--seed", type=int, default=0, show_default=True, help="Root seed for --random.")
@click.option("--family", type=click.Choice(FAMILIES), default="fmn", show_default=True)
@click.option("--r", "radius", type=float, default=None,
              help="Radius (>= 0) for rgg / rd / rg / rfmn and the topology families' radio "
                   "range, in the point file's coordinate units (default: the connectivity "
                   "threshold).")
@click.option("--eps", type=float, default=0.5e-3, show_default=True, help="FMM precision.")
@click.option("--leaf-size", type=int, default=None, help="Leaf size (default: from eps).")
@click.option("--extra", "extra_file", type=click.Path(dir_okay=False), default=None,
              help="Extra (ambient) points that shape the tree but are not nodes.")
@click.option("--connect", type=click.Choice(["bridge", "paper"]), default="bridge",
              show_default=True, help="FMN connection rule.")
@click.option("--adjacency", type=click.Choice(["touching", "edge", "colleague"]),
              default="touching", show_default=True,
              help="FMN rule 2's reading of adjacent leaf boxes: closed squares touching "
                   "(corners too), sharing a side segment, or same-level colleagues.")
@click.option("--clique", type=click.Choice(["full", "star", "mst", "gabriel"]), default="full",
              show_default=True,
              help="FMN rule 1 inside a leaf: all pairs (the paper), a star on the vertex "
                   "nearest the leaf centre, the leaf's Euclidean MST or its Gabriel graph.")
@click.option("--k", "k", type=int, default=6, show_default=True,
              help="Cones of yao / theta, neighbours of knn / mknn.")
@click.option("--beta", type=float, default=1.5, show_default=True,
              help="β of --family beta (1: Gabriel, 2: RNG).")
@click.option("--alpha", type=float, default=2.0944, show_default=True,
              help="Cone angle of --family cbtc in radians (default 2π/3).")
@click.option("--shrink-back", is_flag=True, help="cbtc's shrink-back for boundary nodes.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="results/graph",
              show_default=True, help="Folder for edges.csv and metrics.json.")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), default=None,
              help="Draw the graph to this .png file (a PDF is written beside it).")
def graph(points_file, n_random, seed, family, radius, eps, leaf_size, extra_file, connect,
          adjacency, clique, k, beta, alpha, shrink_back, out_dir, plot_path):
    """Build a graph (FMN, RGG, Delaunay, Gabriel, a restriction or a topology-control family:
    EMST, RNG, β-skeleton, XTC, Yao, Θ, k-NN, LMST, CBTC) and report its metrics.

    POINTS_FILE: a .npy array (N, 2) or a text file of rows x y (commas or spaces, quotes
    allowed, # comments); a header naming x and y picks those columns (id,x,y). --r is in its
    coordinate units. A sample in metres: fmnbench/data/points.csv in the package."""
    import numpy as np

    import fmnbench as fb
    from fmnbench.core.io import load_points
    from fmnbench.core.limits import check_memory, parse_count
    from fmnbench.core.results import (
        atomic_path,
        results_dir,
        writable_file,
        write_json,
        write_provenance,
    )

    # Every option is checked, and the output places too, before any work starts.
    if (points_file is None) == (n_random is None):
        raise click.UsageError("give either a POINTS_FILE or --random N")
    if radius is not None:
        if family not in RADIUS_FAMILIES:
            raise ValueError(f"--r applies to the families {', '.join(RADIUS_FAMILIES)} only; "
                             f"--family {family} has no radius")
        if not (np.isfinite(radius) and radius >= 0):
            raise ValueError(f"--r must be a finite radius >= 0; got {radius}")
    if seed < 0:
        raise ValueError(f"--seed must be >= 0; got {seed}")
    if plot_path is not None:
        if not plot_path.lower().endswith(".png"):
            raise ValueError(f"--plot {plot_path!r}: give a .png file name (a PDF is written "
                             "beside it)")
        writable_file(plot_path, "--plot")
    out = results_dir(out_dir, "graph")
    if points_file is not None:
        points = load_points(points_file)
    else:
        n_random = parse_count(n_random, "--random")
        check_memory(n_random, "--random")
        rng = np.random.default_rng(np.random.SeedSequence(seed))
        points = rng.uniform(-1.0, 1.0, size=(n_random, 2))
    check_memory(len(points), "the number of points")
    extra = load_points(extra_file, "extra points") if extra_file else None
    unlimited = ("emst", "rng", "beta", "xtc", "yao", "theta", "knn", "mknn")
    radius_defaulted = radius is None and family in RADIUS_FAMILIES and family not in unlimited
    if radius_defaulted:
        radius = fb.connectivity_threshold(points)
    tree = None
    if family in TOPOLOGY:
        from fmnbench.graphs.topology_families import build_topology

        g = build_topology(family, points, radius, k=k, beta=beta, alpha=alpha,
                           shrink_back=shrink_back)
    elif family in ("fmn", "rfmn"):
        g = fb.fmn(points, eps=eps, leaf_size=leaf_size, extra_points=extra, connect=connect,
                   adjacency=adjacency, clique=clique)
        tree = g.meta["tree"]
    elif family == "rgg":
        g = fb.rgg(points, radius)
    elif family in ("delaunay", "rd"):
        g = fb.delaunay(points)
    else:
        g = fb.gabriel(points)
    if family in ("rd", "rg", "rfmn"):
        g = fb.restrict(g, radius)

    with atomic_path(out / "edges.csv") as tmp, open(tmp, "w") as fh:
        fh.write("i,j,length" + (",kind" if g.kinds is not None else "") + "\n")
        names = g.kind_names()
        for idx, ((i, j), length) in enumerate(zip(g.edges.tolist(), g.lengths().tolist())):
            fh.write(f"{i},{j},{length:.17g}" + (f",{names[idx]}" if names else "") + "\n")
    metrics = fb.summary(g)
    metrics.update(family=family, r=radius)
    if tree is not None:
        metrics["tree"] = tree.summary()
        metrics["components_paper"] = g.meta["components_paper"]
    notes = _field_measures(g, family, radius, seed, metrics)
    if radius is not None:  # --r is in the points' units: say when it is far from their scale
        from fmnbench.metrics.point_scale import radius_scale_note

        scale_note = radius_scale_note(points, radius, g.n_edges)
        if scale_note:
            notes.append(scale_note)
    if metrics["efficiency_euclidean"] is None:
        zero = int(np.count_nonzero(g.lengths() == 0))
        notes.append(f"Euclidean efficiency is undefined: {zero} edge(s) join coincident points "
                     "(distance 0, so 1/d is infinite); hop efficiency is reported")
    explained = _default_notes(g, family, radius, radius_defaulted, metrics)
    notes += [note for _, note in explained]
    notes = metrics["notes"] = metrics.pop("notes", []) + notes  # + summary's (0/0 ratios)
    for note in notes:
        click.echo(f"note: {note}", err=True)
    write_json(out / "metrics.json", metrics)
    write_provenance(out, config=dict(family=family, r=radius, eps=eps, leaf_size=leaf_size,
                                      connect=connect, adjacency=adjacency, clique=clique,
                                      k=k, beta=beta, alpha=alpha, shrink_back=shrink_back,
                                      points=points_file,
                                      random=n_random),
                     seed=seed)
    click.echo(f"{g.name}: {g.n_nodes} nodes, {g.n_edges} edges, "
               f"{metrics['components']} component(s)"
               + "".join(f" ({short})" for short, _ in explained)
               + f"; wrote {out}/edges.csv, metrics.json")
    if plot_path:
        from fmnbench.plots.drawing import draw_graph
        from fmnbench.plots.style import save_figure, use_agg

        plt = use_agg()

        fig, ax = plt.subplots(figsize=(7, 7))
        title = f"{g.name}: N={g.n_nodes}, {g.n_edges} edges"
        draw_graph(ax, g, tree=tree, title=title)
        stem = plot_path[:-4]
        paths = save_figure(fig, stem)
        click.echo("plot: " + ", ".join(paths))


def _field_measures(g, family, radius, seed, metrics) -> list[str]:
    """Add the topology-control measures to ``metrics`` (stretch against UDG(r) for the radius
    families, whose links all lie in it) and mend energies beyond the f64 range; the notes."""
    from fmnbench.metrics.field_report import energy_range_notes, field_summary

    notes = energy_range_notes(metrics, g)
    from fmnbench.metrics.path_stretch import EXACT_MAX

    reference = radius if family in RADIUS_FAMILIES else None
    # above EXACT_MAX nodes: 8 sampled sources (2 x 8 Dijkstra runs, ~1 min at 1e6 loaded)
    sources = None if g.n_nodes <= EXACT_MAX else 8
    metrics["field"] = field_summary(g, reference=reference, stretch_sources=sources, seed=seed)
    if metrics["field"]["power_cost"] is None:
        notes.append("field.power_cost lies outside the float64 range: reported as null, its "
                     "log10 in field.power_cost_log10")
    return notes


def _default_notes(g, family, radius, radius_defaulted, metrics) -> list[tuple[str, str]]:
    """What a default or a rule did silently, as (short form for the summary line, note): the
    radius chosen for the user (and what it leaves of the graph) and rule 4's bridge edges."""
    notes = []
    k = metrics["components"]
    if radius_defaulted:
        left = ("connected" if k == 1 else f"disconnected: {k} components") if family != "rgg" \
            else "connected by definition"
        notes.append((f"r = {radius:.6g}: the RGG's connectivity threshold, --r not given",
                      f"--r not given: r = {radius:.6g}, the RGG's connectivity threshold (the "
                      f"smallest r that connects RGG(r)); {g.name} is then {left}"))
    bridges = g.meta.get("n_bridge_edges", 0) if isinstance(g.meta, dict) else 0
    if bridges:
        paper = g.meta["components_paper"]
        added = f"{bridges} bridge edge{'s' if bridges > 1 else ''} added"
        kept = " before the restriction to r" if family == "rfmn" else ""
        notes.append((f"the paper's rules leave {paper}; {added}",
                      f"the paper's rules leave {paper} components; {added} to connect "
                      f"them{kept} (--connect paper adds none)"))
    return notes

"""The trial sweep behind Figures 5 and 6 (computed once, plotted twice).

Each trial draws ``n_points`` uniform points in the scenario's bounds from its own random stream
(``SeedSequence(seed)`` → purpose ``sweep`` → trial index), builds ONE quad-tree (the ambient
charges of the scenario are its extra points when ``ambient_in_tree``), ONE FMN, ONE Delaunay and
ONE Gabriel graph, and the RGG edges for every r from one ``query_pairs`` at ``r_max``. For each
family (RGG, RD, RG, RFMN) the edges are sorted by length once; the restriction to ``r`` is a
prefix of that order, so two radii with the same prefix length give the same graph and its
metrics are computed once (in particular every r past a graph's longest edge).

Per trial and family, for every r: edge count, hop and Euclidean efficiency, uni/omni energy,
number of components; plus the degree distribution at r = the trial's own connectivity
threshold (the longest EMST edge of that trial's points), the FMN's longest edge (the smallest
r with RFMN(r) = FMN) and the number of components left by the paper's three rules alone.

Trials are saved one ``.npz`` each as they finish (:class:`fmnbench.core.results.TrialStore`, keyed
by a hash of the config without the trial count), so an interrupted sweep resumes, and a rerun
with the same seed gives identical numbers.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from ..core.config import Field, at_least, in_open_unit, load_config, positive, resolve
from ..core.results import save_npz, write_text
from ..core.trialdata import BANDS, PER_R, band, degree_matrix, derived, families_of, stack
from ..graphs.topology_families import TOPOLOGY
from . import sweep_topology as ST

#: The readings of "adjacent leaf boxes" and the leaf-clique variants fmn() knows.
ADJACENCY_READINGS = ("touching", "edge", "colleague")
CLIQUE_VARIANTS = ("full", "star", "mst", "gabriel")

SWEEP_SCHEMA = {
    "scenario": Field("str", "scenario.toml"),
    "seed": Field("int", 20190410),
    "trials": Field("int", 100, at_least(1)),
    "n_points": Field("int", 1000, at_least(3)),
    "eps": Field("float", 0.5e-3, in_open_unit),
    "leaf_size": Field("int", 0, at_least(0), help="0: from eps by FMMLIB2D's table"),
    "ambient_in_tree": Field("bool", True),
    "connect": Field("str", "bridge", choices=("bridge", "paper")),
    "adjacency": Field("str", "touching", choices=ADJACENCY_READINGS,
                       help="which leaf boxes count as adjacent (fmn's adjacency=)"),
    "clique": Field("str", "full", choices=CLIQUE_VARIANTS,
                    help="the edges inside a leaf (fmn's clique=)"),
    "r_min": Field("float", 0.05, positive),
    "r_max": Field("float", 0.36, positive),
    "r_count": Field("int", 24, at_least(2)),
    "r_spacing": Field("str", "linear", choices=("linear", "log")),
    "euclidean_sources": Field("int", 0, at_least(0),
                               help="0: exact Euclidean efficiency; m: estimate from m sources"),
    "topology": Field("strs", [], choices=TOPOLOGY,
                      help="topology-control families beside RGG, RD, RG, RFMN "
                           "(experiments.sweep_topology)"),
}
QUICK_SCHEMA = {k: Field(v.kind, None, v.check, v.choices) for k, v in SWEEP_SCHEMA.items()}

FIG_SCHEMA = {
    "title": Field("str", ""),
    "sweep": SWEEP_SCHEMA,
    "quick": QUICK_SCHEMA,
    "plot": {
        "band": Field("str", "q10-q90", choices=BANDS),
        "degree_r": Field("str", "own_threshold", choices=("own_threshold",)),
    },
}


def load_sweep_config(path, quick=False, trials=None, seed=None, scenario=None) -> dict:
    """The sweep table of a figure config, with the ``[quick]`` overrides and CLI overrides
    (``scenario``: a name of :data:`fmnbench.motion.scenario.NAMED` or ``READINGS``, or a TOML
    path)."""
    from ..motion.scenario import scenario_choice

    path = Path(path)
    cfg = load_config(path, FIG_SCHEMA)
    sw = dict(cfg["sweep"])
    if quick:
        sw.update({k: v for k, v in cfg["quick"].items() if v is not None})
    if trials is not None:
        if int(trials) < 1:
            raise ValueError(f"trials must be >= 1; got {trials}")
        sw["trials"] = int(trials)
    if seed is not None:
        sw["seed"] = int(seed)
    ST.labels(sw["topology"])  # no repeats
    if not sw["r_min"] < sw["r_max"]:
        raise ValueError(f"{path}: key 'sweep.r_min': must be < r_max")
    if scenario is not None:
        where, keys = scenario_choice(scenario)  # uniform: ambient_in_tree = false
        sw.update(keys, scenario=str(where))
    else:
        sw["scenario"] = str(resolve(sw["scenario"], path))
    return {"file": str(path), "sweep": sw, "plot": cfg["plot"], "title": cfg["title"]}


def radii(sw: dict) -> np.ndarray:
    if sw["r_spacing"] == "log":
        return np.geomspace(sw["r_min"], sw["r_max"], sw["r_count"])
    return np.linspace(sw["r_min"], sw["r_max"], sw["r_count"])


def store_key(sw: dict) -> str:
    """Hash of everything that changes a trial's numbers (not the trial count, not where the
    trials run)."""
    from ..core.results import config_key

    k = {key: v for key, v in sw.items() if key != "trials"}
    if not k.get("topology"):  # sweeps without topology families keep their key (and cache)
        k.pop("topology", None)
    k["scenario"] = Path(sw["scenario"]).read_text()  # content, not path
    k["version"] = 1
    return config_key(k)


def _sorted_family(points, edges):
    """``(graph, order, lengths)``: the family's canonical graph, its edges' positions by
    increasing length (stable) and those lengths."""
    from ..core.graph import Graph

    g = Graph.from_edges(points, edges)
    lengths = g.lengths()
    order = np.argsort(lengths, kind="stable")
    return g, order, lengths[order]


def _prefix_graph(g, order: np.ndarray, k: int):
    """The graph of ``g``'s ``k`` shortest edges (positions ``order[:k]``): the rows of the
    canonical (lexicographically sorted) ``g.edges`` kept in their order, which is exactly
    ``Graph.from_edges`` of those edges, without sorting them again."""
    from ..core.graph import Graph

    return Graph(g.points, g.edges[np.sort(order[:k])])


def _graph_metrics(points, edges, metrics_mod, sources=None):
    """The per-r metrics of a graph on ``points``: ``edges`` an edge list, or a Graph."""
    from ..core.graph import Graph

    g = edges if isinstance(edges, Graph) else Graph.from_edges(points, edges)
    out = {"edges": g.n_edges}
    out["eff_hop"] = metrics_mod.efficiency(g, "hop")
    if sources is None:
        out["eff_euclidean"] = metrics_mod.efficiency(g, "euclidean")
        out["se_euclidean"] = 0.0
    else:
        out["eff_euclidean"], out["se_euclidean"] = metrics_mod.efficiency(
            g, "euclidean", sources=sources)
    out["energy_uni"] = metrics_mod.energy_uni(g)
    out["energy_omni"] = metrics_mod.energy_omni(g)
    out["components"] = metrics_mod.n_components(g)
    return out


def compute_trial(sw: dict, charges_xy: np.ndarray, trial: int, rs: np.ndarray,
                  only_fmn: bool = False) -> dict:
    """All numbers of one trial, as a dict of arrays (see the module docstring).

    ``only_fmn``: the RFMN rows only (for sensitivity studies of the tree parameters; the
    other families do not depend on the tree)."""
    from scipy.spatial import cKDTree

    from ..core.seeds import rng
    from ..graphs.fmn_rules import fmn
    from ..graphs.proximity import connectivity_threshold, delaunay, gabriel
    from ..tree.build import quadtree

    t = {}
    t0 = time.perf_counter()
    lo, hi = _bounds(sw)
    gen = rng(sw["seed"], "sweep", trial)
    pts = gen.uniform(lo, hi, (sw["n_points"], 2))
    m = sw["euclidean_sources"]
    # One source sample per trial, shared by every family and r (common random numbers).
    sources = None if m == 0 or m >= len(pts) else np.sort(
        gen.choice(len(pts), size=m, replace=False)).astype(np.int32)
    tree = quadtree(pts, eps=sw["eps"], leaf_size=sw["leaf_size"] or None,
                    extra_points=charges_xy if sw["ambient_in_tree"] else None)
    g_fmn = fmn(pts, tree=tree, connect=sw["connect"], adjacency=sw["adjacency"],
                clique=sw["clique"])
    t["tree_fmn"] = time.perf_counter() - t0
    if only_fmn:
        thr = connectivity_threshold(pts)
        r_top = float(max(rs.max(), thr))
        return _family_rows(pts, {"RFMN": g_fmn.edges}, rs, thr, r_top, sources, {
            "components_paper": np.int64(g_fmn.meta.get("components_paper", 1))}, t)
    t0 = time.perf_counter()
    g_d = delaunay(pts)
    t["delaunay"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    g_g = gabriel(pts)
    t["gabriel"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    thr = connectivity_threshold(pts)
    r_top = float(max(rs.max(), thr))
    pairs = cKDTree(pts).query_pairs(r_top * (1 + 1e-9), output_type="ndarray")
    t["rgg_pairs"] = time.perf_counter() - t0

    fams = {"RGG": pairs, "RD": g_d.edges, "RG": g_g.edges, "RFMN": g_fmn.edges}
    names = sw.get("topology", [])
    t0 = time.perf_counter()
    fams.update(ST.restricted_edges(pts, names))
    t_top = time.perf_counter() - t0
    extra = {"components_paper": np.int64(g_fmn.meta.get("components_paper", 1)),
             "n_bridge_edges": np.int64(g_fmn.meta.get("n_bridge_edges", 0)),
             "n_leaves": np.int64(int(tree.is_leaf.sum()))}
    out = _family_rows(pts, fams, rs, thr, r_top, sources, extra, t)
    if names:
        from ..metrics import path_efficiency as M

        t0 = time.perf_counter()
        rows = ST.per_r_rows(pts, names, rs, thr, r_top, sources,
                             lambda p, e, s: _graph_metrics(p, e, M, s))
        out.update(rows)
        out["time_topology"] = np.float64(t_top + time.perf_counter() - t0)
    return out


def _family_rows(pts, fams, rs, thr, r_top, sources, extra, t):
    from ..metrics import path_efficiency as M

    out = {"radii": rs, "threshold": np.float64(thr), **extra}
    t_eff = 0.0
    for name, edges in fams.items():
        g, order, l = _sorted_family(pts, edges)
        if name == "RGG":  # l ascending: the pairs within r_top are a prefix
            top = int(np.count_nonzero(l <= r_top))
            order, l = order[:top], l[:top]
        e = g.edges[order]
        out[f"longest_{name}"] = np.float64(l[-1] if len(l) else 0.0)
        out[f"total_edges_{name}"] = np.int64(len(l))
        ks = np.searchsorted(l, rs, side="right")
        cache = {}
        rows = {key: np.zeros(len(rs)) for key in PER_R}
        t1 = time.perf_counter()
        for i, k in enumerate(ks):
            k = int(k)
            if k not in cache:
                cache[k] = _graph_metrics(pts, _prefix_graph(g, order, k), M, sources)
            for key in PER_R:
                rows[key][i] = cache[k][key]
        t_eff += time.perf_counter() - t1
        out[f"n_distinct_{name}"] = np.int64(len(cache))
        for key in PER_R:
            out[f"{key}_{name}"] = rows[key]
        k_thr = int(np.searchsorted(l, thr, side="right"))
        deg = np.bincount(e[:k_thr].ravel(), minlength=len(pts))
        out[f"degree_{name}"] = np.bincount(deg).astype(np.int64)
    t["metrics"] = t_eff
    for key, v in t.items():
        out[f"time_{key}"] = np.float64(v)
    return out


def _bounds(sw):
    from ..motion.scenario import load_scenario

    return load_scenario(sw["scenario"]).bounds


def cache_dir(out: Path, sw: dict, cache=None, only_fmn: bool = False) -> Path:
    """Where the sweep's trials live: ``<cache>/sweep_<key>`` (``rfmn_<key>`` for the RFMN-only
    rows of a tree variant), with ``cache`` defaulting to ``<out>/cache`` so that all of a
    run's files stay under its output folder. Figures that share a sweep (fig5, fig6, claims)
    share its trials when given one ``cache`` (``reproduce all`` does)."""
    root = Path(cache if cache is not None else Path(out) / "cache")
    if only_fmn:
        return root / f"rfmn_{store_key(dict(sw, only_fmn=True))}"
    return root / f"sweep_{store_key(sw)}"


def _trial(sw: dict, charges_xy: np.ndarray, rs: np.ndarray, only_fmn: bool, trial: int):
    """One trial as an executor task (a module-level function, so it pickles)."""
    return compute_trial(sw, charges_xy, trial, rs, only_fmn=only_fmn)


def run_sweep(sw: dict, out: Path, progress=True, max_trials=None, desc="sweep",
              cache=None, executor=None, only_fmn: bool = False) -> list[dict]:
    """Run (or resume) the sweep; returns the finished trials in order.

    ``executor``: an :class:`fmnbench.core.executors.ExecutorSpec` (default serial; ``auto``
    resolved for the trials still to do); every finished trial is saved as it arrives.
    ``max_trials`` stops after that many NEW trials (for tests of resuming). ``only_fmn``: the
    RFMN rows only (:func:`compute_trial`; a store of its own). A trial another process saved
    in the meantime is not computed again (serial executor: identical runs on one folder share
    the work)."""
    from functools import partial

    from tqdm import tqdm

    from ..core.executors import ExecutorSpec
    from ..core.results import TrialStore
    from ..motion.scenario import load_scenario

    executor = executor or ExecutorSpec()
    scen = load_scenario(sw["scenario"])
    charges_xy, _ = scen.charges()
    rs = radii(sw)
    folder = cache_dir(out, sw, cache, only_fmn)
    store = TrialStore(folder, folder.name)
    todo = [i for i in range(sw["trials"]) if not store.done(i)]
    if max_trials is not None:
        todo = todo[:max_trials]
    task = partial(_trial, sw, charges_xy, rs, only_fmn)
    chosen = executor.resolved(len(todo))
    if chosen.kind != "serial":
        desc = f"{desc} ({chosen.describe()})"
        if executor.kind == "auto" and progress:
            tqdm.write(f"{desc}: {len(todo)} trials in {chosen.n_workers()} worker processes "
                       "(one per core, 1 Taichi thread each); --executor serial runs them in "
                       "this process, with the same results", file=sys.stderr)
    executor = chosen
    with tqdm(total=sw["trials"], initial=sw["trials"] - len(todo), desc=desc,
              disable=not progress, unit="trial") as bar:
        if executor.kind == "serial":
            for i in todo:
                if not store.path(i).exists():
                    store.save(i, **task(i))
                bar.update(1)
        else:
            for i, result in executor.map(task, todo):
                store.save(i, **result)
                bar.update(1)
    trials = [store.load(i) for i in range(sw["trials"])]
    return [t for t in trials if t is not None]


#: The quantities of the CSV summary, in row order: the saved ones, then the ratios.
CSV_QUANTITIES = PER_R + tuple(q for m in ("hop", "euclidean")
                               for q in (f"eff_per_edge_{m}", f"eff_per_energy_uni_{m}",
                                         f"eff_per_energy_omni_{m}"))


def write_csv(trials: list[dict], path: Path, band_kind: str) -> Path:
    """Long-format summary: family, r, quantity, mean, low, high."""
    rs = trials[0]["radii"]
    lines = ["family,r,quantity,mean,low,high,n_trials"]
    for name in families_of(trials):
        for key in CSV_QUANTITIES:
            vals = derived(trials, name, key)
            mean, lo, hi = band(vals, band_kind)
            for j, r in enumerate(rs):
                lines.append(f"{name},{r:.6g},{key},{mean[j]:.10g},{lo[j]:.10g},{hi[j]:.10g},"
                             f"{len(trials)}")
    return write_text(path, "\n".join(lines) + "\n")


def save_stacked(trials, path: Path) -> Path:
    """The trials stacked into one ``.npz`` (``sweep.npz``; degree counts zero padded)."""
    keys = [k for k in trials[0] if not k.startswith("degree_")]
    arrays = {k: stack(trials, k) for k in keys}
    for name in families_of(trials):
        arrays[f"degree_{name}"] = degree_matrix(trials, name)
    return save_npz(path, **arrays)



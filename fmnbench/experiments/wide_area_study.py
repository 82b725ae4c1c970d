"""``fmnbench routing``: end-to-end routing over the whole swarm, with link failures.

Per trial (robots drawn from the scenario with the stream ``wide_area``/trial): one quad-tree
(the scenario's charges as extra points), its domains (maximal boxes of at most
``domain_size`` robots, shared by every family), and per family (FMN, FMN-star: the FMN whose
leaves hold a star instead of a clique, D, G, RGG within the robots' connectivity threshold R
or ``radius``) and per F: the hierarchical routing (:func:`fmnbench.wide_area`: domains
augmented to (F+1)-edge-connected, domain pairs to F+1 links, R3 in every domain), and
``pairs`` source–target pairs drawn uniformly (uniform demand: each pair carries
``load`` · N / pairs, capacity 1 per link).

Failure sets: ``failure_sets`` draws of F links in every R3-protected domain plus F links of
every adjacent domain pair (the worst case the design protects: ≤ F per domain and per pair),
and the no-failure set first. For each set and pair: the hierarchical route (delivered, hops,
walk hops, length), flat shortest paths recomputed on the same surviving graph (hops; the
Euclidean shortest length from Dijkstra), GPSR on the family's own graph without the failed
links (delivered, hops, length; against the family graph's own flat paths); the max link
utilisation of each; the reconfiguration times (each domain's local update, the border
graph's or H's tables, the flat all-pairs recompute; after inter-domain failures the
incremental update of the border graph and exit tables, :mod:`fmnbench.routing.border_update`,
for the whole set and for each of its inter-domain links alone, beside the from-scratch
rebuild). The same on ``snapshots`` of a motion run (the robots move; the
tree, the domains and every graph are rebuilt from their positions).

Trials are cached one ``.npz`` each (TrialStore keyed by the config), so a run resumes.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..core.config import Field, at_least, positive, resolve
from .run_tables import comma_names, load_run_table, run_table_key
from .wide_area_reconfig import inter_domain_times, inter_times, local_times, single_link_times

ALL_FAMILIES = ("FMN", "FMN-star", "D", "G", "RGG")

_RUN = {
    "scenario": Field("str", "scenario.toml"),
    "seed": Field("int", 20190410),
    "robots": Field("int", 1000, at_least(10)),
    "trials": Field("int", 1, at_least(1)),
    "F": Field("str", "1,2"),
    "domain_size": Field("int", 50, at_least(3)),
    "families": Field("str", ",".join(ALL_FAMILIES)),
    "eps": Field("float", 0.5e-3, positive),
    "radius": Field("float", 0.0, at_least(0), help="0: the connectivity threshold"),
    "load": Field("float", 0.2, positive),
    "pairs": Field("int", 600, at_least(1)),
    "failure_sets": Field("int", 4, at_least(0)),
    "lp_max_variables": Field("int", 50000, at_least(1)),
    "snapshots": Field("str", "60,120", help="motion steps at which to repeat (empty: none)"),
    "snapshot_F": Field("int", 1, at_least(1)),
    "snapshot_sets": Field("int", 2, at_least(0)),
    "workers": Field("int", 0, at_least(0), help="processes for the evaluations; 0: CPU count"),
}
SCHEMA = {"title": Field("str", ""), "run": _RUN,
          "quick": {k: Field(v.kind, None, v.check) for k, v in _RUN.items()}}


def _ints(spec: str, name: str, lo: int = 1) -> list[int]:
    try:
        vals = [int(s) for s in str(spec).split(",") if s.strip()]
    except ValueError:
        raise ValueError(f"{name} must be a comma list of integers; got {spec!r}") from None
    if vals and min(vals) < lo:
        raise ValueError(f"{name} must list integers >= {lo}; got {spec!r}")
    return vals


def load_wide_area_config(path=None, quick=False, **overrides) -> dict:
    """The ``[run]`` table of ``configs/wide_area.toml`` (``[quick]`` applied with ``quick``),
    with the command-line overrides that are not None; checked."""
    path, cfg, run = load_run_table(path, "wide_area.toml", SCHEMA, quick, overrides)
    for key, lo in (("robots", 10), ("trials", 1), ("domain_size", 3), ("pairs", 1),
                    ("workers", 0)):
        if isinstance(run[key], bool) or not isinstance(run[key], int) or run[key] < lo:
            raise ValueError(f"{key} must be an integer >= {lo}; got {run[key]!r}")
    Fs = _ints(run["F"], "F")
    if not Fs or max(Fs) > 3:
        raise ValueError(f"F must list values in 1..3; got {run['F']!r}")
    run["F"] = ",".join(map(str, dict.fromkeys(Fs)))
    if run["snapshot_F"] > 3:
        raise ValueError(f"snapshot_F must be 1, 2 or 3; got {run['snapshot_F']}")
    _ints(run["snapshots"], "snapshots", lo=0)
    run["families"] = ",".join(comma_names(run["families"], ALL_FAMILIES, "families"))
    from ..core.limits import check_memory

    check_memory(run["robots"], "robots")
    run["scenario"] = str(resolve(run["scenario"], path))
    return {"file": str(path), "title": cfg["title"], "run": run, "quick": bool(quick)}


def store_key(run: dict) -> str:
    # 4: exits by fewest robot hops over the border graph; 5: inter-domain reconfiguration timed
    return run_table_key(run, version=5)


def family_graphs(points, tree, run: dict, families) -> tuple[dict, float]:
    from ..graphs.fmn_rules import fmn
    from ..graphs.proximity import connectivity_threshold, delaunay, gabriel, rgg

    r = run["radius"] or connectivity_threshold(points)
    build = {"FMN": lambda: fmn(points, tree=tree),
             "FMN-star": lambda: fmn(points, tree=tree, clique="star"),
             "D": lambda: delaunay(points), "G": lambda: gabriel(points),
             "RGG": lambda: rgg(points, r)}
    return {f: build[f]() for f in families}, float(r)


def draw_failures(wa, F: int, gen) -> list:
    """F links in every R3-protected domain and F links of every adjacent domain pair joined by
    at least F+1 links (after augmentation, all but pairs of tiny domains)."""
    out = []
    for t in wa.tables:
        if t.plan is not None and t.graph.n_edges >= F:
            for k in gen.choice(t.graph.n_edges, F, replace=False):
                out.append(tuple(int(v) for v in t.ids[t.graph.edges[k]]))
    e = wa.graph.edges[wa.cross]
    la, lb = wa.label[e[:, 0]], wa.label[e[:, 1]]
    key = np.minimum(la, lb) * len(wa) + np.maximum(la, lb)
    for k in np.unique(key):
        rows = np.flatnonzero(key == k)
        if rows.size >= F + 1:  # a pair that cannot have F+1 links is not protected
            for i in gen.choice(rows, F, replace=False):
                out.append((int(e[i, 0]), int(e[i, 1])))
    return out


def _walk_stats(paths, points, keys, n_links, per_pair):
    """(delivered (P,), hops (P,), length (P,), link load (n_links,)) of routes (None: lost);
    ``keys``: the routed graph's sorted link keys (:func:`_link_keys`)."""
    P = len(paths)
    ok = np.zeros(P, bool)
    hops = np.full(P, np.nan)
    length = np.full(P, np.nan)
    used = []
    n = len(points)
    for i, p in enumerate(paths):
        if p is None:
            continue
        ok[i] = True
        p = np.asarray(p, np.int64)
        hops[i] = p.size - 1
        length[i] = float(np.hypot(*(points[p[1:]] - points[p[:-1]]).T).sum())
        used.append(np.minimum(p[:-1], p[1:]) * n + np.maximum(p[:-1], p[1:]))
    k = np.concatenate(used) if used else np.zeros(0, np.int64)
    at = np.searchsorted(keys, k)
    if k.size and (at.max() >= len(keys) or (keys[at] != k).any()):
        raise ValueError("a route crosses a pair that is not a link of the graph")
    # bincount adds in input order: the sums of adding per_pair link by link, route by route
    load = np.bincount(at, weights=np.full(k.size, per_pair), minlength=n_links)
    return ok, hops, length, load


def _link_keys(graph) -> np.ndarray:
    """Sorted keys i * N + j of the links (i < j) of ``graph`` (its edges are sorted)."""
    return graph.edges[:, 0] * graph.n_nodes + graph.edges[:, 1]


def evaluate(graph, dom, F: int, pairs: np.ndarray, n_sets: int, run: dict, gen) -> dict:
    """Every metric of one family's graph at one F (module docstring): arrays (sets+1, P)."""
    from scipy.sparse.csgraph import shortest_path

    from ..routing.flat import flat_routing, shortest_lengths, surviving
    from ..routing.geographic import gpsr
    from ..routing.hierarchical import wide_area

    t0 = time.perf_counter()
    wa = wide_area(graph, dom, F=F, load=run["load"], max_variables=run["lp_max_variables"])
    build_s = time.perf_counter() - t0
    n = graph.n_nodes
    per_pair = run["load"] * n / len(pairs)
    keys_wa, keys_g = _link_keys(wa.graph), _link_keys(graph)
    g_edges = graph.edge_set()
    rows = {k: [] for k in ("h_ok", "h_hops", "h_walk", "h_len", "f_hops", "f_len", "g_ok",
                            "g_hops", "g_len", "gf_hops", "gf_len", "local_all")}
    scal = {k: [] for k in ("local_s", "local_s_median", "domain_s", "flat_s", "mlu_h",
                            "mlu_f", "mlu_g", "n_failed", "inter_s", "scratch_s")}
    single = []
    src = np.unique(pairs[:, 0])
    at = np.searchsorted(src, pairs[:, 0])
    for j in range(n_sets + 1):
        failed = [] if j == 0 else draw_failures(wa, F, gen)
        state = wa.state(failed)
        inter, scratch = inter_domain_times(wa, state, failed)
        if j:
            single += single_link_times(wa, failed)
        routes = state.routes(pairs)
        ok, hops, length, load_h = _walk_stats([r[0] for r in routes], graph.points, keys_wa,
                                               wa.graph.n_edges, per_pair)
        flat = flat_routing(wa.graph, failed)
        _, _, _, load_f = _walk_stats([flat.route(int(s), int(t)) for s, t in pairs],
                                      graph.points, keys_wa, wa.graph.n_edges, per_pair)
        ref_len = shortest_lengths(flat.graph, src)[at, pairs[:, 1]]
        own = [f for f in failed if (min(f), max(f)) in g_edges]
        geo = gpsr(graph, failed=own)
        g_ok, g_hops, g_len, load_g = _walk_stats([geo.route(int(s), int(t)) for s, t in pairs],
                                                  graph.points, keys_g, graph.n_edges, per_pair)
        g_live = surviving(graph, own)  # GPSR's reference: only the sources' rows needed
        gf_hops = shortest_path(g_live.to_scipy(), unweighted=True, directed=False,
                                indices=src)[at, pairs[:, 1]]
        g_ref_len = shortest_lengths(g_live, src)[at, pairs[:, 1]]
        for k, v in (("h_ok", ok), ("h_hops", hops),
                     ("h_walk", np.array([r[1] for r in routes], float)), ("h_len", length),
                     ("f_hops", flat.hops[pairs[:, 0], pairs[:, 1]]), ("f_len", ref_len),
                     ("g_ok", g_ok), ("g_hops", g_hops), ("g_len", g_len),
                     ("gf_hops", gf_hops), ("gf_len", g_ref_len),
                     ("local_all", state.local_seconds)):
            rows[k].append(v)
        busy = state.local_seconds[state.local_seconds > 0]
        for k, v in (("local_s", float(state.local_seconds.max())),
                     ("local_s_median", float(np.median(busy)) if busy.size else 0.0),
                     ("domain_s", state.domain_seconds), ("flat_s", flat.recompute_seconds),
                     ("mlu_h", load_h.max()), ("mlu_f", load_f.max()),
                     ("mlu_g", load_g.max()), ("n_failed", len(failed)),
                     ("inter_s", inter), ("scratch_s", scratch)):
            scal[k].append(v)
    sizes = np.array([t.ids.size for t in wa.tables])
    out = {k: np.array(v) for k, v in rows.items()}
    out.update({k: np.array(v, float) for k, v in scal.items()})
    single = np.array(single, float).reshape(-1, 2)
    out.update(single_s=single[:, 0], single_cpu_s=single[:, 1], entries=wa.routing_entries(),
               protection=wa.protection_entries(), domain_of=sizes[wa.label],
               gpsr_entries=graph.degrees().astype(np.int64),
               info=np.array([build_s, wa.plan_seconds, len(wa), len(wa.added_intra),
                              wa.energy_intra, len(wa.added_inter), wa.energy_inter,
                              len(wa.short_pairs), int(wa.protected().sum()),
                              int(sum(t.refused for t in wa.tables)),
                              int(sizes[~wa.protected()].sum()),
                              float((graph.lengths() ** 2).sum())]))
    return out


INFO = ("build_s", "plan_s", "domains", "added_intra", "energy_intra", "added_inter",
        "energy_inter", "short_pairs", "protected_domains", "refused_domains",
        "unprotected_robots", "family_energy")


def _positions(run: dict, trial: int):
    """(robots at step 0, [(step, positions)] at the snapshot steps) of one trial."""
    from ..core.seeds import rng
    from ..motion.scenario import load_scenario
    from ..motion.simulation import MotionParams, Simulation

    scen = load_scenario(run["scenario"])
    pts = scen.sample_robots(run["robots"], rng(run["seed"], "wide_area", trial))
    steps = sorted(set(_ints(run["snapshots"], "snapshots", lo=0)))
    snaps = []
    if steps:
        sim = Simulation(scen, pts, MotionParams(eps=run["eps"]))
        for k in range(max(steps) + 1):
            if k in steps:
                snaps.append((k, sim.x.copy()))
            if k < max(steps):
                sim.evaluate()
                sim.advance()
    return scen, pts, snaps


def _domains(pts, scen, run):
    """The quad-tree of the robots (the scenario's charges as extra points) and its domains."""
    from ..routing.domains import local_domains
    from ..tree.build import quadtree

    tree = quadtree(pts, eps=run["eps"], extra_points=scen.charges()[0])
    return tree, local_domains(tree, run["domain_size"])


def _pairs(n: int, run: dict, gen) -> np.ndarray:
    """``pairs`` source-target pairs drawn uniformly, source != target."""
    pairs = gen.integers(0, n, (run["pairs"], 2))
    same = pairs[:, 0] == pairs[:, 1]
    pairs[same, 1] = (pairs[same, 1] + 1 + gen.integers(0, n - 1, same.sum())) % n
    return pairs


def _job(task):
    """One (positions, family, F) evaluation, with its own random stream (runs in a worker)."""
    run, pts, pairs, fam, F, n_sets, entropy, key = task
    from ..motion.scenario import load_scenario

    tree, dom = _domains(pts, load_scenario(run["scenario"]), run)
    graphs, _ = family_graphs(pts, tree, run, [fam])
    gen = np.random.default_rng(np.random.SeedSequence(entropy, spawn_key=key))
    return evaluate(graphs[fam], dom, F, pairs, n_sets, run, gen)


def compute_trial(run: dict, trial: int, progress=None) -> dict:
    from ..core.seeds import stream

    families = run["families"].split(",")
    Fs = _ints(run["F"], "F")
    scen, pts, snaps = _positions(run, trial)
    ss = stream(run["seed"], "wide_area_pairs", trial)
    out = {"snapshot_steps": np.array([k for k, _ in snaps], np.int64)}
    tasks, names = [], []
    configs = [("", pts, Fs, run["failure_sets"])] + [
        (f"s{k}_", x, [run["snapshot_F"]], run["snapshot_sets"]) for k, x in snaps]
    for ci, (prefix, x, fs, n_sets) in enumerate(configs):
        gen = np.random.default_rng(np.random.SeedSequence(ss.entropy,
                                                           spawn_key=ss.spawn_key + (ci,)))
        from ..graphs.proximity import connectivity_threshold

        _, dom = _domains(x, scen, run)
        pairs = _pairs(len(x), run, gen)
        r = run["radius"] or connectivity_threshold(x)
        out.update({f"{prefix}points": x, f"{prefix}pairs": pairs,
                    f"{prefix}radius": np.float64(r), f"{prefix}rects": dom.rectangles(),
                    f"{prefix}label": dom.label})
        for fi, fam in enumerate(families):
            for F in fs:
                key = ss.spawn_key + (ci, 1 + fi, F)
                tasks.append((run, x, pairs, fam, F, n_sets, ss.entropy, key))
                names.append(f"{prefix}{fam}_F{F}_")
    from .resilience import _map

    for name, res in zip(names, _map(_job, tasks, run["workers"], progress)):
        out.update({name + k: v for k, v in res.items()})
    return out


def _ratio(num, den, ok):
    m = ok & np.isfinite(num) & np.isfinite(den) & (den > 0)
    return num[m] / den[m]


def summarise_one(t: dict, prefix: str, fam: str, F: int) -> dict:
    """The summary row of one family and F (from one trial's saved arrays)."""
    g = {k[len(f"{prefix}{fam}_F{F}_"):]: v for k, v in t.items()
         if k.startswith(f"{prefix}{fam}_F{F}_")}
    info = dict(zip(INFO, g["info"].tolist()))
    ok = g["h_ok"].astype(bool)
    reach = np.isfinite(g["f_hops"])
    deliv = [float(ok[j][reach[j]].mean()) if reach[j].any() else float("nan")
             for j in range(len(ok))]
    g_ok = g["g_ok"].astype(bool)
    g_reach = np.isfinite(g["gf_hops"])
    g_deliv = [float(g_ok[j][g_reach[j]].mean()) if g_reach[j].any() else float("nan")
               for j in range(len(g_ok))]
    hop = _ratio(g["h_hops"], g["f_hops"], ok)
    walk = _ratio(g["h_walk"], g["f_hops"], ok)
    ln = _ratio(g["h_len"], g["f_len"], ok)
    ghop = _ratio(g["g_hops"], g["gf_hops"], g_ok)
    gln = _ratio(g["g_len"], g["gf_len"], g_ok)
    fail = slice(1, None)
    entries, dom_of = g["entries"], g["domain_of"]
    return {
        **{k: (int(v) if k not in ("build_s", "plan_s", "energy_intra", "energy_inter",
                                   "family_energy") else v) for k, v in info.items()},
        "failure_sets": int(len(ok) - 1),
        "delivered": deliv, "delivered_min_after_failures": min(deliv[1:], default=None),
        "delivered_no_failure": deliv[0],
        "hop_stretch_mean": float(hop.mean()) if hop.size else None,
        "hop_stretch_p95": float(np.percentile(hop, 95)) if hop.size else None,
        "walk_hop_stretch_mean": float(walk.mean()) if walk.size else None,
        "length_stretch_mean": float(ln.mean()) if ln.size else None,
        "mlu": g["mlu_h"].tolist(), "mlu_flat": g["mlu_f"].tolist(),
        "mlu_gpsr": g["mlu_g"].tolist(),
        "state_mean": float(entries.mean()), "state_max": int(entries.max()),
        "state_bound_ok": bool((entries <= dom_of + info["domains"]).all()),
        "protection_state_mean": float(g["protection"].mean()),
        "flat_state": int(len(entries) - 1),
        "gpsr_state_mean": float(g["gpsr_entries"].mean()),
        **local_times(g["local_all"][fail]),
        "reconfig_domain_s_median": float(np.median(g["domain_s"])),
        **inter_times(g["single_s"], g["single_cpu_s"], g["inter_s"][fail],
                       g["scratch_s"][fail]),
        "flat_recompute_s_median": float(np.median(g["flat_s"])),
        "gpsr_delivered": g_deliv,
        "gpsr_delivered_min": float(np.nanmin(g_deliv)),
        "gpsr_hop_stretch_mean": float(ghop.mean()) if ghop.size else None,
        "gpsr_length_stretch_mean": float(gln.mean()) if gln.size else None,
    }


def summarise(run: dict, trials: list[dict]) -> dict:
    families = run["families"].split(",")
    out = {"robots": run["robots"], "trials": len(trials), "F": _ints(run["F"], "F"),
           "domain_size": run["domain_size"], "pairs": run["pairs"], "families": {},
           "snapshots": {}}
    for fam in families:
        out["families"][fam] = {f"F{F}": [summarise_one(t, "", fam, F) for t in trials]
                                for F in out["F"]}
    for k in trials[0]["snapshot_steps"].tolist():
        out["snapshots"][f"step{k}"] = {
            fam: [summarise_one(t, f"s{k}_", fam, run["snapshot_F"]) for t in trials]
            for fam in families}
    return out


def run(out, config=None, quick=False, trials=None, seed=None, progress=True, cfg=None) -> dict:
    """Compute (or resume) the study into ``out``: ``wide_area.json``, ``wide_area.csv``,
    ``wide_area.npz`` and provenance."""
    from tqdm import tqdm

    from ..core.results import TrialStore, save_npz, write_json, write_provenance, write_text

    if cfg is None:
        cfg = load_wide_area_config(config, quick, trials=trials, seed=seed)
    run_ = cfg["run"]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    key = store_key(run_)
    store = TrialStore(out / "cache" / f"wide_area_{key}", key)
    with tqdm(desc="routing", disable=not progress, unit="graph") as bar:
        for i in range(run_["trials"]):
            if not store.done(i):
                store.save(i, **compute_trial(run_, i, bar))
    trials_ = [store.load(i) for i in range(run_["trials"])]
    summary = summarise(run_, trials_)
    summary["seconds"] = time.perf_counter() - t0
    summary["title"] = cfg["title"]
    write_json(out / "wide_area.json", summary)
    cols = ("trial", "snapshot", "family", "F", "delivered_min_after_failures",
            "hop_stretch_mean", "length_stretch_mean", "walk_hop_stretch_mean", "state_mean",
            "state_max", "flat_state", "reconfig_local_s_median", "reconfig_local_s_p95",
            "reconfig_local_s_max", "reconfig_inter_single_s_median",
            "reconfig_inter_single_s_max", "reconfig_inter_single_cpu_s_median",
            "reconfig_inter_single_cpu_s_max", "reconfig_inter_set_s_median",
            "reconfig_inter_set_scratch_s_median", "flat_recompute_s_median",
            "gpsr_delivered_min", "gpsr_hop_stretch_mean", "added_intra", "energy_intra",
            "added_inter", "energy_inter", "short_pairs")
    lines = [",".join(cols)]
    for fam, per_f in summary["families"].items():
        for F, rows in per_f.items():
            for ti, r in enumerate(rows):
                lines.append(",".join(str(v) for v in [ti, "", fam, F[1:]] +
                                      [r[c] for c in cols[4:]]))
    for step, fams in summary["snapshots"].items():
        for fam, rows in fams.items():
            for ti, r in enumerate(rows):
                lines.append(",".join(str(v) for v in [ti, step, fam, run_["snapshot_F"]] +
                                      [r[c] for c in cols[4:]]))
    write_text(out / "wide_area.csv", "\n".join(lines) + "\n")
    t = trials_[0]
    save_npz(out / "wide_area.npz", families=np.array(run_["families"].split(",")),
             F=np.array(summary["F"]), **{k: v for k, v in t.items() if not k.startswith("s")
                                           or k == "snapshot_steps"})
    write_provenance(out, config=cfg, seed=run_["seed"], figure="wide_area",
                     quick=bool(cfg.get("quick", quick)))
    return summary

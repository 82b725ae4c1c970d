"""``fmnbench reproduce topology`` (ours): FMNs against the topology-control families.

Per trial and point distribution (``uniform`` in the scenario's bounds, or the scenario's
``scenario`` robots; each from its own seeded stream), every family of :data:`FAMILIES` is built
at every radius of fig5's grid: the FMN with each leaf clique (full, star, mst, gabriel), the
Delaunay and Gabriel graphs and the EMST, RNG, β-skeleton (β = 1.5) and XTC once, then
restricted to ``r`` (exactly the families under the range: their witnesses lie within ``r``);
RGG, LMST (both variants), Yao6, Θ6, CBTC and k-NN6 (OR and mutual) at each ``r``.

Per family and ``r`` (:data:`METRICS`): edges, hop and Euclidean efficiency (sampled sources,
shared by every family of a trial), both per edge and per unit omnidirectional energy, mean
degree and power cost (α = 2); at the radii of ``field_r`` and ``r_pareto`` only (NaN
elsewhere: they cost most) the field's measures (:data:`FIELD`): mean physical degree, sender
interference (max, mean), receiver interference (max), stretch against ``UDG(r)`` (mean, max
over sampled sources; Euclidean length) and crossings. Equal graphs (a restriction past a
graph's longest link, a per-r family that stopped changing, XTC = RNG in general position)
have their measures computed once, the per-r families share UDG(r)'s rows
(:func:`fmnbench.graphs.topology_links.sharing`) and the stretches of one r share the
reference's searches (:func:`fmnbench.metrics.path_stretch.stretches`). Trials are cached one
``.npz`` each (:class:`TrialStore`), so a run resumes and a rerun gives the same numbers.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..core.config import Field, at_least, in_open_unit, positive, resolve
from .common import load_study_config

NAME = "topology"
SCHEMA = {
    "title": Field("str", ""),
    "scenario": Field("str", "scenario.toml"),
    "seed": Field("int", 20190410),
    "trials": Field("int", 30, at_least(1)),
    "n_points": Field("int", 1000, at_least(3)),
    "eps": Field("float", 0.5e-3, in_open_unit),
    "r_min": Field("float", 0.05, positive),
    "r_max": Field("float", 0.34, positive),
    "r_count": Field("int", 20, at_least(1)),
    "r_spacing": Field("str", "log", choices=("linear", "log")),
    "distributions": Field("strs", ["uniform", "scenario"], choices=("uniform", "scenario")),
    "efficiency_sources": Field("int", 32, at_least(0)),
    "stretch_sources": Field("int", 8, at_least(1)),
    "r_pareto": Field("float", 0.15, positive),
    "field_r": Field("floats", [0.08, 0.25]),
    "quick": {"trials": Field("int", 3, at_least(1)), "n_points": Field("int", 150, at_least(3)),
              "r_count": Field("int", 4, at_least(1))},
}

#: Families in the saved arrays' order: the FMN variants first (the claims compare them with
#: every other family), then the paper's baselines, then topology control.
FMN_VARIANTS = ("FMN", "FMN-star", "FMN-mst", "FMN-gabriel")
FAMILIES = (*FMN_VARIANTS, "RGG", "RD", "RG", "EMST", "RNG", "BETA1.5", "XTC", "LMST", "LMST∩",
            "YAO6", "THETA6", "CBTC", "KNN6", "MKNN6")
#: Per family and r.
METRICS = ("edges", "eff_hop", "eff_euclidean", "eff_hop_per_edge", "eff_euclidean_per_edge",
           "eff_hop_per_energy", "eff_euclidean_per_energy", "degree", "physical_degree",
           "interference_max", "interference_mean", "receiver_interference_max", "power",
           "stretch_mean", "stretch_max", "crossings")


def load_topology_config(path=None, quick=False, seed=None, trials=None) -> dict:
    cfg, path = load_study_config(NAME, SCHEMA, path, quick, seed)
    if trials is not None:
        cfg["trials"] = int(trials)
    if cfg["r_max"] < cfg["r_min"]:
        raise ValueError(f"r_max ({cfg['r_max']}) must be >= r_min ({cfg['r_min']})")
    cfg["scenario"] = str(resolve(cfg["scenario"], path))
    return cfg


def radii(cfg: dict) -> np.ndarray:
    if cfg["r_count"] == 1:
        return np.array([cfg["r_min"]])
    if cfg["r_spacing"] == "log":
        return np.geomspace(cfg["r_min"], cfg["r_max"], cfg["r_count"])
    return np.linspace(cfg["r_min"], cfg["r_max"], cfg["r_count"])


def _streams(cfg, dist: str, trial: int):
    """Generators of the points and of the sampled sources of ``dist`` in ``trial``: children
    of the trial's ``topology`` stream (one pair per distribution name)."""
    from ..core.seeds import stream

    children = stream(cfg["seed"], "topology", trial).spawn(2 * len(SCHEMA["distributions"]
                                                                     .choices))
    i = SCHEMA["distributions"].choices.index(dist)
    return np.random.default_rng(children[2 * i]), np.random.default_rng(children[2 * i + 1])


def _points(scen, dist: str, n: int, gen) -> np.ndarray:
    if dist == "uniform":
        lo, hi = scen.bounds
        return gen.uniform(lo, hi, (n, 2))
    return scen.sample_robots(n, gen)


#: The field's measures, computed at the radii of ``field_r`` only (NaN elsewhere).
FIELD = ("physical_degree", "interference_max", "interference_mean",
         "receiver_interference_max", "stretch_mean", "stretch_max", "crossings")


#: Why a mean of the summary can be NaN (written null, with a note).
NULL_REASONS = {
    "stretch_": "measured at the radii of field_r and r_pareto only (NaN elsewhere); infinite "
                "where the family disconnects a pair that UDG(r) joins",
    **dict.fromkeys(FIELD, "measured at the radii of field_r and r_pareto only")}


def field_radii(cfg: dict, rs: np.ndarray) -> np.ndarray:
    """Indices into ``rs`` of the radii nearest ``field_r`` and ``r_pareto`` (sorted, unique)."""
    want = [*cfg["field_r"], cfg["r_pareto"]]
    return np.unique([int(np.argmin(np.abs(rs - w))) for w in want])


def _path_metrics(g, sources) -> dict:
    """Edges, efficiencies (sampled ``sources``: the estimate), degree and power of ``g``."""
    import fmnbench as fb

    e = g.n_edges
    hop = fb.efficiency(g, "hop", sources=sources)
    euc = fb.efficiency(g, "euclidean", sources=sources)
    if sources is not None:  # (estimate, standard error): the estimate
        hop, euc = hop[0], euc[0]
    omni = fb.energy_omni(g)
    return {"edges": e, "eff_hop": hop, "eff_euclidean": euc,
            "eff_hop_per_edge": hop / e if e else 0.0,
            "eff_euclidean_per_edge": euc / e if e else 0.0,
            "eff_hop_per_energy": hop / omni if omni else 0.0,
            "eff_euclidean_per_energy": euc / omni if omni else 0.0,
            "degree": 2.0 * e / g.n_nodes, "power": fb.power_cost(g)}


def _field_metrics(graphs: dict, udg, cfg, seed) -> dict:
    """``{key: FIELD measures}`` of the distinct ``graphs`` (``{key: Graph}``) at one r (``udg``:
    UDG(r), the stretch's reference, searched once for all of them)."""
    import fmnbench as fb

    from ..metrics.path_stretch import stretches

    keys = list(graphs)
    st = stretches([graphs[k] for k in keys], udg,
                   sources=min(cfg["stretch_sources"], udg.n_nodes), seed=seed)
    out = {}
    for key, s in zip(keys, st, strict=True):
        g = graphs[key]
        inter = fb.interference(g) if g.n_edges else np.zeros(1)
        recv = fb.interference(g, kind="receiver")
        out[key] = {"physical_degree": float(np.mean(fb.physical_degree(g))),
                    "interference_max": float(inter.max()),
                    "interference_mean": float(inter.mean()),
                    "receiver_interference_max": float(recv.max()) if len(recv) else 0.0,
                    "stretch_mean": s["mean"], "stretch_max": s["max"],
                    "crossings": float(fb.crossings(g))}
    return out


def _edge_key(g) -> bytes:
    """Identifies a graph on the trial's points by its (canonical) edges."""
    import hashlib

    return hashlib.blake2b(g.edges.tobytes(), digest_size=16).digest() + bytes(
        str(g.n_edges), "ascii")


def _builders(pts, scen, cfg):
    """``{family: f(r) -> Graph}``: fixed graphs restricted to r, or built at each r."""
    import fmnbench as fb

    fixed = {f"FMN{'' if c == 'full' else '-' + c}": fb.fmn(
        pts, eps=cfg["eps"], extra_points=scen.charges_xy, clique=c)
        for c in ("full", "star", "mst", "gabriel")}
    fixed.update({"RD": fb.delaunay(pts), "RG": fb.gabriel(pts), "EMST": fb.emst(pts),
                  "RNG": fb.rng(pts), "BETA1.5": fb.beta_skeleton(pts, 1.5), "XTC": fb.xtc(pts)})
    per_r = {"RGG": lambda r: fb.rgg(pts, r), "LMST": lambda r: fb.lmst(pts, r),
             "LMST∩": lambda r: fb.lmst(pts, r, "intersection"),
             "YAO6": lambda r: fb.yao(pts, 6, r), "THETA6": lambda r: fb.theta(pts, 6, r),
             "CBTC": lambda r: fb.cbtc(pts, r), "KNN6": lambda r: fb.knn(pts, 6, r),
             "MKNN6": lambda r: fb.knn(pts, 6, r, mutual=True)}
    out = {}
    for f in FAMILIES:
        if f in fixed:
            out[f] = (lambda r, g=fixed[f]: fb.restrict(g, r))
        else:
            out[f] = per_r[f]
    return out


def compute_trial(cfg: dict, trial: int) -> dict:
    """One trial: ``values`` (distributions, families, radii, metrics) and ``seconds``."""
    import fmnbench as fb

    from ..graphs.topology_links import sharing
    from ..motion.scenario import load_scenario

    t0 = time.perf_counter()
    scen = load_scenario(cfg["scenario"])
    rs = radii(cfg)
    dists = cfg["distributions"]
    values = np.zeros((len(dists), len(FAMILIES), len(rs), len(METRICS)))
    for d, dist in enumerate(dists):
        gen_pts, gen = _streams(cfg, dist, trial)
        pts = _points(scen, dist, cfg["n_points"], gen_pts)
        m = cfg["efficiency_sources"]
        sources = None if m == 0 or m >= len(pts) else np.sort(
            gen.choice(len(pts), size=m, replace=False)).astype(np.int32)
        seed = int(gen.integers(2**31))
        build = _builders(pts, scen, cfg)
        field = set(field_radii(cfg, rs).tolist())
        path = {}  # edge key -> path metrics: equal graphs (over r and families) are computed once
        for k, r in enumerate(rs):
            udg = fb.rgg(pts, r)
            with sharing():  # the per-r families find UDG(r)'s rows (and LMST's choices) once
                graphs = {fam: udg if fam == "RGG" else build[fam](float(r)) for fam in FAMILIES}
            keys = {fam: _edge_key(g) for fam, g in graphs.items()}
            for fam, g in graphs.items():
                if keys[fam] not in path:
                    path[keys[fam]] = _path_metrics(g, sources)
            fm = _field_metrics({keys[f]: graphs[f] for f in FAMILIES}, udg, cfg, seed) \
                if k in field else {}
            for f, fam in enumerate(FAMILIES):
                row = dict(path[keys[fam]], **fm.get(keys[fam], dict.fromkeys(FIELD, np.nan)))
                values[d, f, k] = [row[m] for m in METRICS]
    return {"values": values, "seconds": np.array(time.perf_counter() - t0)}


def run(out, config=None, quick=False, trials=None, seed=None, progress=True,
        executor=None) -> dict:
    """Compute (or resume) the study into ``out``: ``topology.npz`` (``values`` of shape
    (trials, distributions, families, radii, metrics), ``r``), ``summary.json`` (means over
    trials) and provenance; returns ``{"summary": ...}``. ``executor``: where the trials run
    (an :class:`fmnbench.core.executors.ExecutorSpec`; default serial), each saved as it
    arrives."""
    from functools import partial

    from tqdm import tqdm

    from ..core.results import TrialStore, config_key, save_npz, write_json, write_provenance

    out = Path(out)
    cfg = load_topology_config(config, quick, seed, trials)
    key = {k: v for k, v in cfg.items() if k not in ("trials", "quick", "title", "r_pareto")}
    key["scenario"] = Path(cfg["scenario"]).read_text()
    store = TrialStore(out / "cache" / f"topology_{config_key(key)}", config_key(key))
    todo = [i for i in range(cfg["trials"]) if not store.done(i)]
    with tqdm(total=cfg["trials"], initial=cfg["trials"] - len(todo), desc=NAME,
              disable=not progress, unit="trial") as bar:
        if executor is None or executor.kind == "serial":
            for i in todo:
                store.save(i, **compute_trial(cfg, i))
                bar.update(1)
        else:
            for i, result in executor.map(partial(compute_trial, cfg), todo):
                store.save(i, **result)
                bar.update(1)
    done = [store.load(i) for i in range(cfg["trials"])]
    values = np.stack([t["values"] for t in done])
    rs = radii(cfg)
    save_npz(out / "topology.npz", values=values, r=rs,
             seconds=np.array([float(t["seconds"]) for t in done]))
    mean = values.mean(axis=0)
    summary = {"families": list(FAMILIES), "fmn_variants": list(FMN_VARIANTS),
               "metrics": list(METRICS), "distributions": cfg["distributions"],
               "r": rs.tolist(), "trials": cfg["trials"], "n_points": cfg["n_points"],
               "r_pareto": float(rs[int(np.argmin(np.abs(rs - cfg["r_pareto"])))]),
               "mean": {dist: {fam: {m: mean[d, f, :, j].tolist()
                                     for j, m in enumerate(METRICS)}
                               for f, fam in enumerate(FAMILIES)}
                        for d, dist in enumerate(cfg["distributions"])}}
    write_json(out / "summary.json", summary, NULL_REASONS)
    write_provenance(out, config=cfg, seed=cfg["seed"], figure=NAME, quick=bool(quick))
    return {"summary": summary}

"""``fmnbench scale``: wall time vs N for every stage, with fitted log-log slopes.

Per N (a ladder 1e3, 3e3, 1e4, ... or an explicit list) and per repeat:

* ``tree``: the quad-tree (``uniform``/``clusters``: of the points; ``scenario``: of the robots
  with the scenario's charges as extra points);
* ``fmm``: the FMM on that tree (uniform/clusters: N-body with N(0,1) charges at the points,
  self excluded; scenario: the ambient charges evaluated at the robots);
* ``fmn``: the FMN assembled on the same tree; ``delaunay`` (scipy), ``gabriel``
  (:func:`fmnbench.graphs.proximity.gabriel`), ``rgg`` at r = L sqrt(c log N / N);
* ``direct`` (N <= direct_max) and ``pyfmmlib`` (lfmm2dparttarg, iprec=2, when installed);
* the topology-control measures on that Gabriel graph (``field = true``): ``physical_degree``,
  ``interference`` (sender and receiver), ``crossings``, and ``stretch`` of the Gabriel graph
  restricted to the RGG's radius against that RGG, from ``stretch_sources`` sampled sources.
* the fastest peers (:mod:`fmnbench.graphs.peer_delaunay`): ``gabriel_kernel`` (Qhull + the
  Gabriel kernel) and, when the optional ``triangle`` is installed, ``delaunay_triangle``
  (Triangle's triangulation) and ``gabriel_triangle`` (Triangle + the kernel). The summary's
  ``fastest_peer`` names, per N, the fastest Delaunay and the fastest Delaunay + Gabriel and
  their ratio to tree + FMN.
* with ``topology = true``, the topology-control families (:data:`TOPOLOGY_STAGES`): EMST, RNG,
  XTC, Yao6 and Θ6 and kNN6 without a radio range, LMST and CBTC at the RGG's r.

Median wall times are reported; peak memory is the process's max RSS after each N; the FMM
error is the relative L2 error vs the direct sum (on a sample of targets above direct_max).

Cold and warm are reported apart, because a user of one command waits for the cold one:

* ``cold_s``: each stage's first call in the process, on a warm-up problem of
  ``WARM_UP_N`` points (Taichi's front-end transform and JIT of the stage's kernels, first
  imports, first-touched memory, and the work), with ``warm_up_warm_s`` its second call and
  ``compile_s`` the difference; ``cold_fresh`` says whether Taichi started in this run (when
  an earlier call in the process had already prepared kernels, cold is not a fresh
  process's). The stages run in the order of ``STAGES``, so a stage's cold time leaves out
  the kernels an earlier stage prepared (the FMN's leaves out the tree's);
* per N, ``first_s``: the first call at that N (new sizes, new kernel instances, first-touched
  buffers), and ``warm_s``: the median of the later repeats (None with one repeat).
"""

from __future__ import annotations

import csv
import resource
import time
from pathlib import Path

import numpy as np

from ..core.config import Field, at_least, in_open_unit, load_config, positive, resolve
from .scale_fits import slope_fits, slope_note

SCHEMA = {
    "title": Field("str", ""),
    "n": Field("str", "1e5"),
    "distribution": Field("str", "uniform", choices=("uniform", "clusters", "scenario")),
    "repeats": Field("int", 3, at_least(1)),
    "eps": Field("float", 0.5e-6, in_open_unit),
    "seed": Field("int", 20190410),
    "rgg_c": Field("float", 0.5, positive),
    "direct_max": Field("int", 30000, at_least(0)),
    "error_sample": Field("int", 1000, at_least(1)),
    "pyfmmlib": Field("bool", True),
    "scenario": Field("str", "scenario.toml"),
    "field": Field("bool", True),
    "stretch_sources": Field("int", 8, at_least(1)),
    "topology": Field("bool", True),
}

#: Topology-control stages: name -> (family of ``build_topology``, uses the RGG's r).
TOPOLOGY_STAGES = {"emst": ("emst", False), "rng": ("rng", False), "xtc": ("xtc", False),
                   "yao6": ("yao", False), "theta6": ("theta", False), "knn6": ("knn", False),
                   "lmst": ("lmst", True), "cbtc": ("cbtc", True)}
STAGES = ("tree", "fmm", "fmn", "delaunay", "gabriel", "rgg", "direct", "pyfmmlib",
          "gabriel_kernel", "delaunay_triangle", "gabriel_triangle",
          "physical_degree", "interference", "crossings", "stretch", *TOPOLOGY_STAGES)
#: The stages that build a Delaunay triangulation / a Gabriel graph (the peers of tree + FMN).
DELAUNAY_STAGES = ("delaunay", "delaunay_triangle")
GABRIEL_STAGES = ("gabriel", "gabriel_kernel", "gabriel_triangle")
#: The size of the warm-up problem whose first calls give ``cold_s``.
WARM_UP_N = 2000
LADDER_STEPS = (1, 3)


def fastest_peer(median_s: dict) -> dict:
    """The fastest Delaunay and Delaunay + Gabriel stages among those timed (names and
    seconds) and how many times tree + FMN each takes (None where a stage is missing)."""
    out = {}
    build = (median_s["tree"] + median_s["fmn"]) if {"tree", "fmn"} <= median_s.keys() else None
    for kind, stages in (("delaunay", DELAUNAY_STAGES), ("gabriel", GABRIEL_STAGES)):
        timed = {k: median_s[k] for k in stages if median_s.get(k) is not None}
        best = min(timed, key=timed.get) if timed else None
        out[f"{kind}_stage"] = best
        out[f"{kind}_s"] = timed[best] if best else None
        out[f"{kind}_over_tree_fmn"] = (timed[best] / build if best and build else None)
    return out


def parse_n(spec) -> list[int]:
    """'1e5' -> [1000, 3000, 10000, 30000, 100000]; '1000,5000' -> [1000, 5000]."""
    from ..core.limits import check_memory, parse_count

    spec = str(spec).strip()
    parts = [s for s in spec.split(",") if s.strip()] or [spec]
    try:
        sizes = [parse_count(s, "n") for s in parts]
    except ValueError as exc:
        raise ValueError(f"{exc} (n is a number like 1e5 or a comma list like 1000,5000)"
                         ) from None
    if min(sizes) < 1:
        raise ValueError(f"n must be >= 1; got {spec!r}")
    check_memory(max(sizes), "n")
    if "," in spec:
        return sorted(set(sizes))
    top = sizes[0]
    out = []
    k = 3
    while True:
        for s in LADDER_STEPS:
            v = s * 10**k
            if v <= top:
                out.append(v)
        if 10 ** (k + 1) > top:
            break
        k += 1
    if not out or out[-1] != top:
        out.append(top)
    return sorted(set(out))


def load_scale_config(path=None, **overrides) -> dict:
    from ..core.config import CONFIG_DIR

    path = Path(path) if path is not None else CONFIG_DIR / "scale.toml"
    cfg = load_config(path, SCHEMA, overrides)
    cfg["scenario"] = str(resolve(cfg["scenario"], path))
    cfg["file"] = str(path)
    parse_n(cfg["n"])
    return cfg


def _problem(cfg, n, rng):
    """(tree points, sources, charges, targets-or-None, domain side)."""
    dist = cfg["distribution"]
    if dist == "uniform":
        pts = rng.uniform(-1.0, 1.0, (n, 2))
        return pts, pts, rng.normal(size=n), None, 2.0
    if dist == "clusters":
        k = max(1, int(round(np.sqrt(n) / 4)))
        centres = rng.uniform(-0.9, 0.9, (k, 2))
        which = rng.integers(0, k, n)
        sigma = 10.0 ** rng.uniform(-3, -1, k)
        pts = np.clip(centres[which] + rng.normal(size=(n, 2)) * sigma[which, None], -1, 1)
        return pts, pts, rng.normal(size=n), None, 2.0
    from ..motion.scenario import load_scenario

    scen = load_scenario(cfg["scenario"])
    robots = scen.sample_robots(n, rng)
    xy, q = scen.charges()
    lo, hi = scen.bounds
    return robots, xy, q, robots, float(hi - lo)


def _pyfmmlib_available() -> bool:
    try:
        import pyfmmlib  # noqa: F401
    except ImportError:
        return False
    return True


def _pyfmmlib(sources, charges, targets):
    import pyfmmlib

    n = len(sources)
    if targets is None:
        tg, nt, ift = np.zeros((2, 1)), 0, 0
    else:
        tg, nt, ift = np.asfortranarray(targets.T), len(targets), 1
    out = pyfmmlib.lfmm2dparttarg(
        2, np.asfortranarray(sources.T), 1, charges.astype(complex), 0, np.zeros(n, complex),
        np.zeros((2, n)), int(targets is None), int(targets is None), 0, nt, tg, ift,
        np.zeros(max(nt, 1), complex), ift, np.zeros((2, max(nt, 1)), complex), 0,
        np.zeros((3, max(nt, 1)), complex))
    if out[0] != 0:
        raise RuntimeError(f"pyfmmlib returned ier={out[0]}")
    return out


def _stage_fns(cfg, pts, src, q, trg, side, n):
    from scipy.spatial import Delaunay

    from ..graphs import proximity as baselines
    from ..graphs.fmn_rules import fmn
    from ..multipole.driver import direct, fmm
    from ..tree.build import quadtree

    eps = cfg["eps"]
    state = {}

    def tree():
        state["tree"] = (quadtree(pts, eps=eps, extra_points=src) if trg is not None
                         else quadtree(pts, eps=eps))

    def run_fmm():
        state["fmm"] = fmm(src, q, targets=trg, eps=eps, tree=state["tree"],
                           return_timings=True)

    r_rgg = side * np.sqrt(cfg["rgg_c"] * np.log(max(n, 2)) / n)
    fns = {
        "tree": tree,
        "fmm": run_fmm,
        "fmn": lambda: fmn(pts, tree=state["tree"]),
        "delaunay": lambda: Delaunay(pts) if n >= 3 else None,
        "gabriel": lambda: state.__setitem__("gabriel", baselines.gabriel(pts)),
        "rgg": lambda: state.__setitem__("rgg", baselines.rgg(pts, r_rgg)),
    }
    from ..graphs import peer_delaunay as peers

    fns["gabriel_kernel"] = lambda: peers.gabriel_by(pts, "qhull")
    if "triangle" in peers.available_engines():
        fns["delaunay_triangle"] = lambda: peers.triangulation(pts, "triangle")
        fns["gabriel_triangle"] = lambda: peers.gabriel_by(pts, "triangle")
    if cfg["field"]:
        fns.update(_field_stage_fns(cfg, state))
    if cfg.get("topology", True):
        from ..graphs.topology_families import build_topology

        for stage, (family, ranged) in TOPOLOGY_STAGES.items():
            fns[stage] = (lambda f=family, rr=(r_rgg if ranged else None):
                          build_topology(f, pts, rr))
    if n <= cfg["direct_max"]:
        fns["direct"] = lambda: state.__setitem__("direct", direct(src, q, trg))
    if cfg["pyfmmlib"] and _pyfmmlib_available():
        fns["pyfmmlib"] = lambda: _pyfmmlib(src, q, trg)
    return fns, state


def _field_stage_fns(cfg, state) -> dict:
    """The field's measures on the Gabriel graph of the ``gabriel`` stage (run after it)."""
    from ..graphs.proximity import restrict
    from ..metrics import field_measures as fm
    from ..metrics.path_stretch import stretch

    def run_stretch():
        udg = state["rgg"]
        stretch(restrict(state["gabriel"], udg.meta["r"]), udg,
                sources=cfg["stretch_sources"], seed=cfg["seed"])

    return {
        "physical_degree": lambda: fm.physical_degree(state["gabriel"]),
        "interference": lambda: (fm.interference(state["gabriel"], "sender"),
                                 fm.interference(state["gabriel"], "receiver")),
        "crossings": lambda: fm.crossings(state["gabriel"]),
        "stretch": run_stretch,
    }


def _fmm_error(cfg, state, src, q, trg, rng):
    from ..multipole.driver import direct

    res = state["fmm"]
    targets = src if trg is None else trg
    if "direct" in state:
        pd, gd = state["direct"]
        idx = slice(None)
    else:
        idx = rng.choice(len(targets), min(cfg["error_sample"], len(targets)), replace=False)
        pd, gd = direct(src, q, targets[idx])

    def rel(a, b):
        return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300))

    return rel(res.potential[idx], pd), rel(res.gradient[idx], gd)


def _peak_rss_gb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2


def run(cfg: dict, out_dir, progress=True) -> dict:
    """Run the scaling study of ``cfg``; write scale.csv, scale.json, provenance; return the
    JSON-ready summary."""
    from ..core import runtime

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    ns = parse_n(cfg["n"])
    cold_fresh = not runtime.settings()["initialised"]
    runtime.ensure_init()
    rng = np.random.default_rng(np.random.SeedSequence(cfg["seed"]))
    notes = []
    if cfg["pyfmmlib"] and not _pyfmmlib_available():
        notes.append("pyfmmlib not installed: its column is empty")

    # cold: the first call of every stage on a small warm-up problem; compile: minus a warm call
    cold_s, warm_up_warm_s, compile_s = {}, {}, {}
    wpts, wsrc, wq, wtrg, wside = _problem(cfg, WARM_UP_N, rng)
    fns, _ = _stage_fns(cfg, wpts, wsrc, wq, wtrg, wside, WARM_UP_N)
    for name, fn in fns.items():
        t0 = time.perf_counter()
        fn()
        t1 = time.perf_counter()
        fn()
        t2 = time.perf_counter()
        cold_s[name], warm_up_warm_s[name] = t1 - t0, t2 - t1
        compile_s[name] = max(0.0, (t1 - t0) - (t2 - t1))

    rows, per_n = [], []
    from tqdm import tqdm

    bar = tqdm(total=len(ns) * cfg["repeats"], disable=not progress, desc="scale", unit="run")
    for n in ns:
        times = {}
        errors = None
        for rep in range(cfg["repeats"]):
            pts, src, q, trg, side = _problem(cfg, n, rng)
            fns, state = _stage_fns(cfg, pts, src, q, trg, side, n)
            for name, fn in fns.items():
                if name == "direct" and rep > 0:
                    continue  # O(N^2): once per N
                t0 = time.perf_counter()
                fn()
                times.setdefault(name, []).append(time.perf_counter() - t0)
            if rep == 0:
                errors = _fmm_error(cfg, state, src, q, trg, rng)
                fmm_stages = dict(state["fmm"].timings)
            bar.update(1)
        rec = {"n": n, "median_s": {k: float(np.median(v)) for k, v in times.items()},
               "min_s": {k: float(np.min(v)) for k, v in times.items()},
               "runs": {k: len(v) for k, v in times.items()},
               "first_s": {k: float(v[0]) for k, v in times.items()},
               "warm_s": {k: float(np.median(v[1:])) if len(v) > 1 else None
                          for k, v in times.items()},
               "fmm_rel_err": {"potential": errors[0], "gradient": errors[1],
                               "sampled": n > cfg["direct_max"]},
               "fmm_stages_s": fmm_stages, "peak_rss_gb": _peak_rss_gb()}
        per_n.append(rec)
        for k in STAGES:
            if k in times:
                rows.append({"n": n, "stage": k, "median_s": rec["median_s"][k],
                             "min_s": rec["min_s"][k], "runs": rec["runs"][k],
                             "first_s": rec["first_s"][k], "warm_s": rec["warm_s"][k],
                             "fmm_rel_err_potential": errors[0],
                             "fmm_rel_err_gradient": errors[1],
                             "peak_rss_gb": rec["peak_rss_gb"]})
    bar.close()
    slopes = fit_slopes(per_n)
    fits = slope_fits(per_n, slopes)
    if slope_note(fits):
        notes.append(slope_note(fits))
    summary = {"config": cfg, "ns": ns, "stages": [s for s in STAGES if any(
        s in r["median_s"] for r in per_n)], "warm_up_n": WARM_UP_N, "cold_s": cold_s,
        "warm_up_warm_s": warm_up_warm_s, "cold_fresh": cold_fresh, "compile_s": compile_s,
        "results": per_n, "slopes": slopes, "slope_fits": fits, "slope_note": slope_note(fits),
        "fastest_peer": [fastest_peer(r["median_s"]) | {"n": r["n"]} for r in per_n],
        "notes": notes}
    with open(out_dir / "scale.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]) if rows else ["n"])
        w.writeheader()
        w.writerows(rows)
    _write(out_dir, summary, cfg)
    return summary


def fit_slopes(per_n) -> dict:
    """Least-squares slope of log(median time) vs log(N) per stage (>= 2 sizes with t > 0)."""
    out = {}
    for s in STAGES:
        pts = [(r["n"], r["median_s"][s]) for r in per_n if r["median_s"].get(s, 0) > 0]
        if len(pts) >= 2:
            x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
            out[s] = float(np.polyfit(x, y, 1)[0])
    return out


def _write(out_dir, summary, cfg):
    from ..core.results import provenance, write_json

    summary["provenance"] = provenance(config=cfg, seed=cfg["seed"])
    write_json(out_dir / "scale.json", summary)

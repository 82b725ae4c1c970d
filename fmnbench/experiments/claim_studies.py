"""The claims' extra studies: connectivity of the paper's rules, the tree across the precision
table, the paper's r against our thresholds, build costs and the FMM's scaling."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ..core.seeds import rng


def verdict_from_fractions(frac_all: float, frac_some: float = None) -> str:
    if frac_all >= 0.999:
        return "holds"
    if (frac_some if frac_some is not None else frac_all) > 0:
        return "holds partly"
    return "does not hold"



def clustered_points(n, k, sigma, gen):
    centers = gen.uniform(-0.8, 0.8, (k, 2))
    lab = gen.integers(0, k, n)
    return np.clip(centers[lab] + sigma * gen.standard_normal((n, 2)), -1, 1)


def connectivity_study(sw, uniform_components, trials, k, sigma) -> dict:
    from ..graphs.fmn_rules import fmn
    from ..motion.scenario import load_scenario
    from ..tree.build import quadtree

    scen = load_scenario(sw["scenario"])
    xy, _ = scen.charges()
    res = {"uniform": [int(c) for c in uniform_components]}
    sc, cl = [], []
    for t in range(trials):
        pts = scen.sample_robots(sw["n_points"], rng(sw["seed"], "claims_scenario", t))
        tr = quadtree(pts, eps=sw["eps"], leaf_size=sw["leaf_size"] or None, extra_points=xy)
        sc.append(int(fmn(pts, tree=tr, connect="paper").meta["components_paper"]))
        pts = clustered_points(sw["n_points"], k, sigma, rng(sw["seed"], "claims_clustered", t))
        tr = quadtree(pts, eps=sw["eps"], leaf_size=sw["leaf_size"] or None)
        cl.append(int(fmn(pts, tree=tr, connect="paper").meta["components_paper"]))
    res["scenario"], res["clustered"] = sc, cl
    summary = {name: {"trials": len(v), "disconnected": int(sum(c > 1 for c in v)),
                      "max_components": int(max(v))} for name, v in res.items()}
    total = sum(s["disconnected"] for s in summary.values())
    verdict = "holds" if total == 0 else (
        "holds partly" if summary["uniform"]["disconnected"] == 0 else "does not hold")
    return {"verdict": verdict, "measured": summary,
            "note": f"FMN with the paper's three rules only (connect='paper'); clustered = "
                    f"{k} Gaussian clusters, sigma {sigma}. Our default FMN adds 'bridge' edges "
                    "so it is always connected."}


def paper_r_study(scenario_file: str, n_robots: int, seed: int, trials: int,
                  paper_r: float = 0.135) -> dict:
    """How often a draw of our scenario's robots has its connectivity threshold below the
    paper's r = 0.135 ("slightly above the threshold for connectivity")."""
    from ..graphs.proximity import connectivity_threshold
    from ..motion.scenario import load_scenario

    scen = load_scenario(scenario_file)
    thr = np.array([connectivity_threshold(scen.sample_robots(n_robots,
                                                              rng(seed, "paper_r", t)))
                    for t in range(trials)])
    below = thr < paper_r
    frac = float(below.mean())
    return {"verdict": "holds" if frac >= 0.5 else ("holds partly" if frac > 0
                                                    else "does not hold"),
            "measured": {"draws": trials, "n_robots": n_robots,
                         "fraction_of_draws_with_threshold_below_paper_r": frac,
                         "threshold_mean": float(thr.mean()),
                         "threshold_q10_q90": np.percentile(thr, [10, 90]).tolist(),
                         "first_draw_below_paper_r": (int(np.argmax(below)) if below.any()
                                                      else None)},
            "note": "Figures 3-4 show both r = 1.05 x the draw's own threshold and the paper's "
                    "r = 0.135. Our scenario puts 1/5 of the robots in the bottom half, whose "
                    "sparse points set the threshold."}


def _leaf_set(tree):
    lv = tree.leaves
    return set(zip(tree.level[lv].tolist(), tree.ix[lv].tolist(), tree.iy[lv].tolist(),
                   strict=True))


def tree_precision_study(sw, trials) -> dict:
    from ..motion.scenario import load_scenario
    from ..tree.build import LEAF_SIZE_TABLE, leaf_size_for_eps, quadtree

    scen = load_scenario(sw["scenario"])
    xy, _ = scen.charges()
    eps_list = [e for e, _ in LEAF_SIZE_TABLE]
    ref_ls = leaf_size_for_eps(sw["eps"])
    jac_ref = {e: [] for e in eps_list}
    jac_next = {e: [] for e in eps_list[:-1]}
    leaves = {e: [] for e in eps_list}
    for t in range(trials):
        pts = scen.sample_robots(sw["n_points"], rng(sw["seed"], "claims_tree", t))
        sets = {e: _leaf_set(quadtree(pts, eps=e, extra_points=xy)) for e in eps_list}
        ref = _leaf_set(quadtree(pts, leaf_size=ref_ls, extra_points=xy))
        for i, e in enumerate(eps_list):
            a = sets[e]
            jac_ref[e].append(len(a & ref) / len(a | ref))
            leaves[e].append(len(a))
            if i + 1 < len(eps_list):
                b = sets[eps_list[i + 1]]
                jac_next[e].append(len(a & b) / len(a | b))
    table = [{"eps": e, "leaf_size": leaf_size_for_eps(e),
              "mean_leaves": float(np.mean(leaves[e])),
              "jaccard_vs_default": float(np.mean(jac_ref[e])),
              "jaccard_vs_next_eps": float(np.mean(jac_next[e])) if e in jac_next else None}
             for e in eps_list]
    worst = min(r["jaccard_vs_default"] for r in table)
    neighbours = [r["jaccard_vs_next_eps"] for r in table if r["jaccard_vs_next_eps"] is not None]
    verdict = "holds" if worst >= 0.8 else ("holds partly" if max(neighbours) >= 0.8
                                            else "does not hold")
    return {"verdict": verdict,
            "measured": {"default_eps": sw["eps"], "trials": trials, "table": table,
                         "min_jaccard_vs_default": worst},
            "note": "Leaves compared as sets of (level, ix, iy) boxes; scenario robots with the "
                    "ambient charges as extra points. In FMMLIB2D the precision acts on the tree "
                    "only through the leaf size."}


def _scale_rows(p: Path) -> list[dict]:
    """The build-cost rows of a ``fmnbench scale`` summary (``scale.json``); a file that cannot
    be read as one is an error naming it (it was asked for, so it is not skipped silently)."""
    try:
        js = json.loads(p.read_text())
        rows = []
        for r in js["results"]:
            m = r["median_s"]
            rows.append(_with_fastest(
                {"n": r["n"], "tree": m.get("tree"), "fmn": m.get("fmn"), "fmm": m.get("fmm"),
                 "delaunay": m.get("delaunay"), "gabriel": m.get("gabriel")}, m))
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{p}: not a readable fmnbench scale summary ({exc})") from None
    if not rows:
        raise ValueError(f"{p}: a scale summary without results")
    return rows


def cost_study(sw, ladder, scale_json, out) -> tuple[dict, dict]:
    """(build cost claim, FMM O(N) claim) from ``scale_json`` (a ``fmnbench scale`` summary
    this run was given; None: none) when it exists, else from an own ladder of sizes timed
    once and saved in ``<out>/build_cost_ladder.json`` (a rerun into ``out`` reads it back, so
    it reports the same numbers)."""
    from .common import source_label

    p = Path(scale_json) if scale_json is not None else None
    if p is not None and p.is_file():
        rows, source = _scale_rows(p), str(p)
    else:
        rows = _saved_ladder(sw, ladder, Path(out) / "build_cost_ladder.json")
        source = (f"own ladder N = {[int(n) for n in ladder]} "
                  f"({source_label(Path(out) / 'build_cost_ladder.json', out)})")
    # the verdict follows the fastest peer timed (Qhull, Triangle; Gabriel by either filter)
    ok_d = [r["tree"] + r["fmn"] < r["fastest_delaunay"] for r in rows]
    ok_g = [r["tree"] + r["fmn"] < r["fastest_gabriel"] for r in rows]
    ok_e = [r["fmn"] < r["fastest_delaunay"] for r in rows]
    frac = (sum(ok_d) + sum(ok_g)) / (2 * len(rows))
    cost = {"verdict": verdict_from_fractions(frac, frac),
            "measured": {"source": source, "rows_seconds": rows,
                         "fraction_tree_plus_fmn_cheaper_than_D_and_G": frac,
                         "fmn_edges_only_cheaper_than_D": sum(ok_e) / len(rows),
                         "fastest_gabriel_over_tree_plus_fmn_at_largest_n":
                             rows[-1]["fastest_gabriel"] / (rows[-1]["tree"] + rows[-1]["fmn"])},
            "note": "Single-process wall times on this machine (Taichi CPU for tree/FMN). "
                    "Delaunay, Gabriel: Qhull (scipy, the baseline) and Gabriel = Delaunay + "
                    "the numpy filter; the fastest peer columns take the fastest of those, Qhull "
                    "+ the Gabriel kernel and, when installed, Triangle (+ the kernel), and the "
                    "verdict uses them. Parallelism was not studied."}
    return cost, fmm_scaling(np.array([r["n"] for r in rows], float),
                              np.array([r["fmm"] for r in rows], float), source)


def _saved_ladder(sw, ladder, path: Path) -> list[dict]:
    """The own ladder's rows: read from ``path`` when it holds this ladder and configuration,
    else timed now and saved there."""
    from ..core.results import config_key, write_json

    key = config_key({"ladder": [int(n) for n in ladder], "seed": sw["seed"], "eps": sw["eps"],
                      "scenario": Path(sw["scenario"]).read_text()})
    if path.is_file():
        try:
            saved = json.loads(path.read_text())
            if saved.get("key") == key:
                return saved["rows"]
        except (ValueError, KeyError, AttributeError):
            pass  # damaged or foreign: timed again below
    rows = _ladder(sw, ladder)
    write_json(path, {"key": key, "ladder": [int(n) for n in ladder], "rows": rows})
    return json.loads(path.read_text())["rows"]


#: N from which the FMM's time is fitted (below, fixed costs flatten the slope).
FIT_FROM_N = 1e5
#: A fitted slope needs at least this many sizes ...
FIT_MIN_SIZES = 3
#: ... spanning at least this factor from the smallest to the largest.
FIT_MIN_SPAN = 10.0


def fmm_scaling(ns: np.ndarray, tf: np.ndarray, source) -> dict:
    """The O(N) claim: the log-log slope of the FMM's time over N >= :data:`FIT_FROM_N` (all N
    when fewer than :data:`FIT_MIN_SIZES` are that large), and how well t = a N and t = a N
    log N fit there (RMS of the log residuals of a one-parameter fit). A fit over fewer than
    :data:`FIT_MIN_SIZES` sizes or a span under :data:`FIT_MIN_SPAN` x is refused: the verdict
    reads "not measured" and no slope is given."""
    sel = ns >= FIT_FROM_N
    if sel.sum() < FIT_MIN_SIZES:
        sel = np.ones_like(ns, bool)
    fit_n = ns[sel]
    span = float(fit_n.max() / fit_n.min()) if len(fit_n) else 0.0
    n_range = (f"N = {fit_n.min():g} ... {fit_n.max():g} ({len(fit_n)} sizes, span "
               f"{span:.4g}x)" if len(fit_n) else "no sizes")
    measured = {"source": source, "fit_over_n": fit_n.tolist(), "fit_n_range": n_range,
                "ns": ns.tolist(), "fmm_seconds": tf.tolist()}
    rule = (f"a slope needs >= {FIT_MIN_SIZES} sizes spanning >= {FIT_MIN_SPAN:g}x; fitted "
            f"over N >= {FIT_FROM_N:g} (all N if fewer than {FIT_MIN_SIZES} are that large)")
    if len(fit_n) < FIT_MIN_SIZES or span < FIT_MIN_SPAN:
        return {"verdict": f"not measured: needs >= {FIT_MIN_SIZES} sizes spanning >= "
                           f"{FIT_MIN_SPAN:g}x",
                "measured": measured,
                "note": f"no slope fitted over {n_range}: {rule}."}
    x, y = np.log(fit_n), np.log(tf[sel])
    slope = float(np.polyfit(x, y, 1)[0])
    rms = {}
    for model, g in (("a N", x), ("a N log N", x + np.log(x))):
        resid = y - g
        rms[model] = float(np.sqrt(np.mean((resid - resid.mean()) ** 2)))
    verdict = ("holds" if slope <= 1.1 else ("holds partly" if slope <= 1.3
                                             else "does not hold"))
    measured.update(loglog_slope_fmm_time_vs_N=slope, rms_log_residual_of_fit=rms,
                    better_fit=min(rms, key=rms.get))
    return {"verdict": verdict, "measured": measured,
            "note": f"least-squares slope of log(time) on log(N) over {n_range}; {rule}; "
                    "'holds' needs a slope <= 1.1."}


def _with_fastest(row: dict, median_s: dict) -> dict:
    """``row`` with the fastest Delaunay and Delaunay + Gabriel among the timed stages
    (:func:`fmnbench.experiments.scale.fastest_peer`)."""
    from .scale import fastest_peer

    f = fastest_peer(median_s)
    return {**row, "fastest_delaunay": f["delaunay_s"], "fastest_delaunay_by": f["delaunay_stage"],
            "fastest_gabriel": f["gabriel_s"], "fastest_gabriel_by": f["gabriel_stage"]}


def _best_of(fn, *args, reps: int = 3, **kwargs):
    """(shortest wall time over ``reps`` calls of ``fn(*args, **kwargs)``, the last result)."""
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        r = fn(*args, **kwargs)
        ts.append(time.perf_counter() - t0)
    return min(ts), r


def _ladder(sw, ladder):
    from ..graphs import peer_delaunay as peers
    from ..graphs.fmn_rules import fmn
    from ..graphs.proximity import delaunay, gabriel
    from ..motion.scenario import load_scenario
    from ..multipole.driver import fmm
    from ..tree.build import quadtree

    scen = load_scenario(sw["scenario"])
    xy, q = scen.charges()
    rows = []
    for i, n in enumerate(ladder):
        pts = rng(sw["seed"], "claims_scale", i).uniform(-1, 1, (int(n), 2))
        rec = {"n": int(n)}

        rec["tree"], tr = _best_of(quadtree, pts, eps=sw["eps"], extra_points=xy)
        rec["fmn"], _ = _best_of(fmn, pts, tree=tr)
        rec["fmm"], _ = _best_of(fmm, xy, q, targets=pts, eps=sw["eps"], tree=tr)
        rec["delaunay"], _ = _best_of(delaunay, pts)
        rec["gabriel"], _ = _best_of(gabriel, pts)
        timed = dict(rec, gabriel_kernel=_best_of(peers.gabriel_by, pts, "qhull")[0])
        if "triangle" in peers.available_engines():
            timed["delaunay_triangle"] = _best_of(peers.delaunay_by, pts, "triangle")[0]
            timed["gabriel_triangle"] = _best_of(peers.gabriel_by, pts, "triangle")[0]
        rows.append(_with_fastest(rec, timed))
    return rows

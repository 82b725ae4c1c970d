"""The claims report: each claim of the paper, its words, our numbers and a verdict.

Everything here is computed (never hand-written): ``run`` writes ``claims.json`` and
``CLAIMS.md``. Inputs: the fig5/fig6 trial sweep (reused from its cache when present), small
extra studies (connectivity of the paper's rules on uniform, scenario and clustered points; the
tree across the precision table; build costs), ``results/scale/scale.json`` when present, and
sensitivity runs over what the paper leaves open (leaf size over the whole eps table, ambient
charges in the tree or not) — those only recompute RFMN, the one family that depends on the tree.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ..config import CONFIG_DIR, Field, at_least, load_config, positive, resolve
from ..seeds import rng
from ..stats import combine, paired_verdict
from ..trialdata import FAMILIES, derived, stack
from . import sweep as S
from .variants import QUICK_SCHEMA as VARIANT_QUICK
from .variants import SCHEMA as VARIANT_SCHEMA
from .variants import variants_table, where_claims_hold

SCHEMA = {
    "title": Field("str", "Claims"),
    "sweep_config": Field("str", "fig5.toml"),
    "connectivity_trials": Field("int", 100, at_least(1)),
    "clusters": Field("int", 8, at_least(1)),
    "cluster_sigma": Field("float", 0.04, positive),
    "tree_trials": Field("int", 10, at_least(1)),
    "paper_r_draws": Field("int", 200, at_least(1)),
    "variants": VARIANT_SCHEMA,
    "scale_ladder": Field("floats", [1000, 4000, 16000]),
    "scale_json": Field("str", "results/scale/scale.json"),
    "marginal": Field("float", 0.15, positive, help="'marginally': relative gap below this"),
    "quick": {
        "connectivity_trials": Field("int", 5, at_least(1)),
        "tree_trials": Field("int", 2, at_least(1)),
        "paper_r_draws": Field("int", 5, at_least(1)),
        "variants": VARIANT_QUICK,
        "scale_ladder": Field("floats", [500, 1000]),
    },
}

QUOTES = {
    "best_hop_per_edge": "RFMN(xi;r) performs well (and for hop efficiency per edge, the best) "
                         "for all measures of efficiency.",
    "rfmn_equals_fmn": "Note that RFMN(xi;r) = FMN(xi) for sufficiently large r within the "
                       "range shown.",
    "rgg_most_efficient": "Although RGG(xi;r) is most efficient, this network performance comes "
                          "at a high cost in edges",
    "energy_order": "FMNs continue to perform marginally better than Delaunay graphs and "
                    "marginally worse than Gabriel graphs for energy-normalized measures of "
                    "network efficiency.",
    "connected": "By construction, FMN(xi) is connected",
    "tree_precision": "Varying the desired precision in the FMM has very little effect on this "
                      "tree; as a practical matter it can be assumed unique.",
    "build_cost": "G(xi) and D(xi) are more computationally expensive to construct than "
                  "FMN(xi), and parallelism does not change this.",
    "fmm_linear": "The FMM ... enables the simulation cost to be reduced to O(N)",
    "paper_r": "r = 0.135, slightly above the threshold for connectivity.",
}


def _verdict(frac_all: float, frac_some: float = None) -> str:
    if frac_all >= 0.999:
        return "holds"
    if (frac_some if frac_some is not None else frac_all) > 0:
        return "holds partly"
    return "does not hold"


# ---- claims on the sweep ------------------------------------------------------------------
def _per_trial(values: np.ndarray, sel: np.ndarray) -> np.ndarray:
    """One number per trial: the mean over the radii ``sel`` of a (trials, r) array."""
    return values[:, sel].mean(axis=1) if sel.any() else values.mean(axis=1)


def paired_claims(data: dict, seed: int) -> dict:
    """The paired comparisons behind claims 1, 3 and 4: per trial (same points, different
    families), the mean over r >= the mean connectivity threshold of the difference (claim 1:
    hop efficiency per edge, RFMN minus each rival; claim 3: efficiency, RGG minus each other
    family) or of the log ratio (claim 4: efficiency per unit energy, log RFMN/RD and
    log RG/RFMN); each with a seeded 95 % bootstrap interval and a verdict."""
    rs = np.asarray(data["radii"])[0]
    sel = rs >= float(np.mean(data["threshold"]))
    streams = iter(range(10_000))

    def verdict(diffs, label):
        return paired_verdict(diffs, rng(seed, "bootstrap", next(streams)), label)

    out = {"best_hop_per_edge": [], "rgg_most_efficient": [], "energy_order": []}
    rfmn = derived(data, "RFMN", "eff_per_edge_hop")
    for f in ("RGG", "RD", "RG"):
        out["best_hop_per_edge"].append(verdict(
            _per_trial(rfmn - derived(data, f, "eff_per_edge_hop"), sel),
            f"hop efficiency per edge: RFMN - {f}"))
    for metric in ("hop", "euclidean"):
        rgg = derived(data, "RGG", f"eff_{metric}")
        for f in ("RD", "RG", "RFMN"):
            out["rgg_most_efficient"].append(verdict(
                _per_trial(rgg - derived(data, f, f"eff_{metric}"), sel),
                f"{metric} efficiency: RGG - {f}"))
    with np.errstate(divide="ignore", invalid="ignore"):
        for metric in ("hop", "euclidean"):
            for en in ("uni", "omni"):
                q = f"eff_per_energy_{en}_{metric}"
                d, f, g = (derived(data, name, q) for name in ("RD", "RFMN", "RG"))
                for num, den, label in ((f, d, "RFMN / RD"), (g, f, "RG / RFMN")):
                    out["energy_order"].append(verdict(
                        _per_trial(np.log(num / den), sel), f"log {label}, {q}"))
    return out


def sweep_claims(data: dict, marginal: float, seed: int = 0) -> dict:
    """Claims 1-4 from stacked sweep arrays (``data[key]`` of shape (trials, ...)). The
    verdicts of the comparative claims (1, 3, 4) come from :func:`paired_claims`; the
    verdicts from means over trials are kept as ``verdict_by_means``."""
    rs = np.asarray(data["radii"])[0]
    thr = float(np.mean(data["threshold"]))
    conn = rs >= thr
    out = {}
    # 1. best hop efficiency per edge
    means = {f: derived(data, f, "eff_per_edge_hop").mean(axis=0) for f in FAMILIES}
    m = np.stack([means[f] for f in FAMILIES])
    best = np.array(FAMILIES)[m.argmax(axis=0)]
    wins = derived(data, "RFMN", "eff_per_edge_hop") >= np.max(np.stack(
        [derived(data, f, "eff_per_edge_hop") for f in FAMILIES if f != "RFMN"]), axis=0)
    rf = best == "RFMN"
    out["best_hop_per_edge"] = {
        "verdict": _verdict(rf[conn].mean() if conn.any() else 0.0, rf.mean()),
        "measured": {
            "r_where_RFMN_best": rs[rf].round(4).tolist(),
            "best_family_by_r": dict(zip(rs.round(4).tolist(), best.tolist(), strict=True)),
            "fraction_of_r_above_threshold_RFMN_best": float(rf[conn].mean()) if conn.any()
            else 0.0,
            "per_trial_win_rate_above_threshold": float(wins[:, conn].mean()) if conn.any()
            else 0.0,
            "mean_eff_per_edge_hop_at_r_max": {f: float(means[f][-1]) for f in FAMILIES},
            "q10_q90_eff_per_edge_hop_at_r_max": {
                f: np.percentile(derived(data, f, "eff_per_edge_hop")[:, -1], [10, 90]).tolist()
                for f in FAMILIES},
            "mean_threshold": thr,
        },
        "scope": "r >= mean connectivity threshold (verdict); all r listed",
    }
    # 2. RFMN(r) = FMN within the range
    longest = np.asarray(data["longest_RFMN"])
    frac = float((longest <= rs.max()).mean())
    out["rfmn_equals_fmn"] = {
        "verdict": _verdict(frac),
        "measured": {"fraction_of_trials_with_RFMN_eq_FMN_at_r_max": frac,
                     "r_max": float(rs.max()),
                     "longest_FMN_edge_mean": float(longest.mean()),
                     "longest_FMN_edge_q10_q90": np.percentile(longest, [10, 90]).tolist(),
                     "longest_FMN_edge_max": float(longest.max()),
                     "smallest_r_in_grid_with_equality_in_all_trials":
                         (float(rs[rs >= longest.max()][0]) if (rs >= longest.max()).any()
                          else None)},
    }
    # 3. RGG most efficient
    fr = {}
    for metric in ("hop", "euclidean"):
        rgg = derived(data, "RGG", f"eff_{metric}").mean(axis=0)
        others = np.max(np.stack([derived(data, f, f"eff_{metric}").mean(axis=0)
                                  for f in FAMILIES if f != "RGG"]), axis=0)
        fr[metric] = float((rgg >= others * (1 - 1e-12)).mean())
    edges = {f: float(derived(data, f, "edges").mean(axis=0)[np.argmax(conn)] if conn.any()
                      else 0) for f in FAMILIES}
    out["rgg_most_efficient"] = {
        "verdict": _verdict(min(fr.values())),
        "measured": {"fraction_of_r_RGG_most_efficient": fr,
                     "mean_edges_at_first_r_above_threshold": edges},
        "note": "RGG(r) contains every other restricted graph at the same r, so this holds by "
                "construction (efficiency never drops when edges are added).",
    }
    # 4. energy-normalised: RD < RFMN < RG, marginally
    cases, order_ok, marg_ok, ratios = 0, 0, 0, {}
    for metric in ("hop", "euclidean"):
        for en in ("uni", "omni"):
            q = f"eff_per_energy_{en}_{metric}"
            d = derived(data, "RD", q).mean(axis=0)
            f = derived(data, "RFMN", q).mean(axis=0)
            g = derived(data, "RG", q).mean(axis=0)
            sel = conn
            ok = (d[sel] < f[sel]) & (f[sel] < g[sel])
            mg = ok & (np.abs(f[sel] / d[sel] - 1) < marginal) & (np.abs(1 - f[sel] / g[sel])
                                                                     < marginal)
            cases += int(sel.sum())
            order_ok += int(ok.sum())
            marg_ok += int(mg.sum())
            # spread over trials: each trial's ratio averaged over the same r
            per_d = (derived(data, "RFMN", q) / derived(data, "RD", q))[:, sel].mean(axis=1)
            per_g = (derived(data, "RFMN", q) / derived(data, "RG", q))[:, sel].mean(axis=1)
            ratios[q] = {"RFMN_over_RD_mean_over_r": float(np.mean(f[sel] / d[sel])),
                         "RFMN_over_RD_q10_q90_over_trials":
                             np.percentile(per_d, [10, 90]).tolist(),
                         "RFMN_over_RG_mean_over_r": float(np.mean(f[sel] / g[sel])),
                         "RFMN_over_RG_q10_q90_over_trials":
                             np.percentile(per_g, [10, 90]).tolist(),
                         "fraction_of_r_RD_lt_RFMN_lt_RG": float(ok.mean())}
    fo = order_ok / cases if cases else 0.0
    out["energy_order"] = {
        "verdict": "holds" if fo >= 0.75 and marg_ok >= 0.75 * cases else (
            "holds partly" if fo > 0.25 else "does not hold"),
        "measured": {"fraction_of_cases_RD_lt_RFMN_lt_RG": fo,
                     "fraction_of_cases_also_marginal": marg_ok / cases if cases else 0.0,
                     "marginal_threshold": marginal, "by_quantity": ratios},
        "scope": "r >= mean connectivity threshold; 4 quantities (hop/Euclidean x uni/omni)",
    }
    for key, comparisons in paired_claims(data, seed).items():
        out[key]["verdict_by_means"] = out[key]["verdict"]
        out[key]["paired"] = comparisons
        out[key]["verdict"] = combine(comparisons)
    return out


# ---- extra studies ------------------------------------------------------------------------
def clustered_points(n, k, sigma, gen):
    centers = gen.uniform(-0.8, 0.8, (k, 2))
    lab = gen.integers(0, k, n)
    return np.clip(centers[lab] + sigma * gen.standard_normal((n, 2)), -1, 1)


def connectivity_study(sw, uniform_components, trials, k, sigma) -> dict:
    from ..network import fmn
    from ..scenario import load_scenario
    from ..tree import quadtree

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
    from ..baselines import connectivity_threshold
    from ..scenario import load_scenario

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
    from ..scenario import load_scenario
    from ..tree import LEAF_SIZE_TABLE, leaf_size_for_eps, quadtree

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


def cost_study(sw, ladder, scale_json) -> tuple[dict, dict]:
    """(build cost claim, FMM O(N) claim) from scale.json if present, else a small ladder."""
    source = None
    rows = []
    p = Path(scale_json)
    if p.exists():
        try:
            js = json.loads(p.read_text())
            for r in js["results"]:
                m = r["median_s"]
                rows.append({"n": r["n"], "tree": m.get("tree"), "fmn": m.get("fmn"),
                             "fmm": m.get("fmm"), "delaunay": m.get("delaunay"),
                             "gabriel": m.get("gabriel")})
            source = str(p)
        except (ValueError, KeyError, TypeError):
            rows = []
    if not rows:
        rows = _ladder(sw, ladder)
        source = f"own ladder N = {[int(n) for n in ladder]} (no {scale_json})"
    ok_d = [r["tree"] + r["fmn"] < r["delaunay"] for r in rows]
    ok_g = [r["tree"] + r["fmn"] < r["gabriel"] for r in rows]
    ok_e = [r["fmn"] < r["delaunay"] for r in rows]
    frac = (sum(ok_d) + sum(ok_g)) / (2 * len(rows))
    cost = {"verdict": _verdict(frac, frac),
            "measured": {"source": source, "rows_seconds": rows,
                         "fraction_tree_plus_fmn_cheaper_than_D_and_G": frac,
                         "fmn_edges_only_cheaper_than_D": sum(ok_e) / len(rows)},
            "note": "Single-process wall times on this machine (Taichi CPU for tree/FMN, Qhull "
                    "for Delaunay; Gabriel = Delaunay + filter). Parallelism was not studied."}
    return cost, fmm_scaling(np.array([r["n"] for r in rows], float),
                              np.array([r["fmm"] for r in rows], float), source)


#: N from which the FMM's time is fitted (below, fixed costs flatten the slope).
FIT_FROM_N = 1e5


def fmm_scaling(ns: np.ndarray, tf: np.ndarray, source) -> dict:
    """The O(N) claim: the log-log slope of the FMM's time over N >= :data:`FIT_FROM_N` (all N
    when fewer than two are that large), and how well t = a N and t = a N log N fit there
    (RMS of the log residuals of a one-parameter fit)."""
    sel = ns >= FIT_FROM_N
    if sel.sum() < 2:
        sel = np.ones_like(ns, bool)
    x, y = np.log(ns[sel]), np.log(tf[sel])
    slope = float(np.polyfit(x, y, 1)[0]) if sel.sum() >= 2 else float("nan")
    rms = {}
    for model, g in (("a N", x), ("a N log N", x + np.log(x))):
        resid = y - g
        rms[model] = float(np.sqrt(np.mean((resid - resid.mean()) ** 2)))
    verdict = ("holds" if slope <= 1.1 else ("holds partly" if slope <= 1.3
                                             else "does not hold"))
    return {"verdict": verdict,
            "measured": {"source": source, "fit_over_n": ns[sel].tolist(),
                         "loglog_slope_fmm_time_vs_N": slope,
                         "rms_log_residual_of_fit": rms,
                         "better_fit": min(rms, key=rms.get),
                         "ns": ns.tolist(), "fmm_seconds": tf.tolist()},
            "note": f"least-squares slope of log(time) on log(N) over N >= {FIT_FROM_N:g} (all N "
                    "if fewer than two are that large); 'holds' needs a slope <= 1.1."}


def _best_of(fn, *args, reps: int = 3, **kwargs):
    """(shortest wall time over ``reps`` calls of ``fn(*args, **kwargs)``, the last result)."""
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        r = fn(*args, **kwargs)
        ts.append(time.perf_counter() - t0)
    return min(ts), r


def _ladder(sw, ladder):
    from ..baselines import delaunay, gabriel
    from ..multipole import fmm
    from ..network import fmn
    from ..scenario import load_scenario
    from ..tree import quadtree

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
        rows.append(rec)
    return rows


# ---- driver -------------------------------------------------------------------------------
def run(out, config=None, quick=False, trials=None, seed=None, progress=True,
        cache=None, executor=None) -> dict:
    from ..results import write_json, write_provenance, write_text

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = Path(config or CONFIG_DIR / "claims.toml")
    cfg = load_config(path, SCHEMA)
    if quick:
        quick_cfg = dict(cfg["quick"])
        cfg["variants"].update(quick_cfg.pop("variants"))
        cfg.update(quick_cfg)
    sweep_cfg = S.load_sweep_config(resolve(cfg["sweep_config"], path), quick, trials, seed)
    sw = sweep_cfg["sweep"]
    t0 = time.perf_counter()
    main = S.run_sweep(sw, out, progress=progress, desc="claims sweep", cache=cache,
                       executor=executor)
    data = {key: stack(main, key) for key in main[0] if not key.startswith("degree_")}
    claims = sweep_claims(data, cfg["marginal"], sw["seed"])
    claims["connected"] = connectivity_study(sw, data["components_paper"],
                                             cfg["connectivity_trials"], cfg["clusters"],
                                             cfg["cluster_sigma"])
    claims["tree_precision"] = tree_precision_study(sw, cfg["tree_trials"])
    claims["paper_r"] = paper_r_study(sw["scenario"], sw["n_points"], sw["seed"],
                                      cfg["paper_r_draws"])
    claims["build_cost"], claims["fmm_linear"] = cost_study(sw, cfg["scale_ladder"],
                                                            cfg["scale_json"])
    table = variants_table(sw, main, cfg["variants"], cfg["marginal"], out, progress,
                           cache=cache, executor=executor)
    holds_in = where_claims_hold(table)
    for key, c in claims.items():
        c["sensitivity"] = None
        if key in holds_in:
            vs = {cell[key] for cell in table["cells"]}
            c["sensitivity"] = {"verdicts_over_variants": sorted(vs),
                                "robust": vs == {c["verdict"]},
                                "holds_in": holds_in[key]}
    report = {"trials": len(main), "seed": sw["seed"], "n_points": sw["n_points"],
              "euclidean_sources": sw["euclidean_sources"],
              "claims": [{"id": k, "quote": QUOTES[k], **v} for k, v in claims.items()],
              "variants": table, "seconds": time.perf_counter() - t0}
    from .claims_dynamic import dynamic_claims  # the claims on networks in motion (fig7)
    from .claims_dynamic import load_summary as load_dynamic_summary
    from .claims_resilience import load_summary, resilience_claims  # the Remarks' R3 claims

    report["claims"] += resilience_claims(*load_summary(out=out, progress=progress))
    report["claims"] += dynamic_claims(*load_dynamic_summary(out=out, progress=progress),
                                       seed=sw["seed"])
    write_json(out / "claims.json", report)
    write_text(out / "CLAIMS.md", render_markdown(report))
    write_provenance(out, config={"claims": cfg, "sweep": sweep_cfg}, seed=sw["seed"],
                     figure="claims")
    return {"files": [str(out / "CLAIMS.md"), str(out / "claims.json")], "summary": {
        c["id"]: c["verdict"] for c in report["claims"]}}


def _fmt(x):
    if isinstance(x, float):
        return f"{x:.4g}"
    if isinstance(x, list) and len(x) > 8:
        return "[" + ", ".join(_fmt(v) for v in x[:8]) + ", ...]"
    if isinstance(x, list):
        return "[" + ", ".join(_fmt(v) for v in x) + "]"
    return str(x)


SWEEP_PAIRED_NOTE = ("Paired per-trial comparisons (mean over r >= the mean connectivity "
                     "threshold; 95 % bootstrap interval; verdict `holds` / `does not hold` "
                     "only when the interval excludes 0):")


def _readings_summary(report: dict) -> list[str]:
    """The plain answer at the top: under which reading does each failing claim hold?"""
    lines = ["**Is there a reading of the paper under which its claims hold, and what does it "
             "cost?** Each variant changes one choice the paper leaves open (scenario charges, "
             "the meaning of adjacent leaf boxes, leaf size, leaf cliques); verdicts come from "
             f"paired per-trial differences with 95 % bootstrap intervals "
             f"({report['variants']['trials']} trials per variant)."]
    for c in report["claims"]:
        s = c.get("sensitivity")
        if c["verdict"] == "holds" or not s:
            continue
        if s["holds_in"]:
            costs = "; ".join(
                f"{h['axis']}={h['value']} (edges x{_fmt(h['cost_vs_default']['edges'])}, "
                f"energy x{_fmt(h['cost_vs_default']['energy_uni'])} vs default)"
                for h in s["holds_in"])
            lines.append(f"- `{c['id']}` ({c['verdict']} by default) holds under: {costs}.")
        else:
            lines.append(f"- `{c['id']}` ({c['verdict']} by default) holds under none of the "
                         "variants.")
    return lines


def _variants_markdown(table: dict) -> list[str]:
    lines = [f"## Variants ({table['trials']} trials each; RFMN recomputed on the same points, "
             "other families unchanged)", "",
             "| axis | value | best hop/edge | RFMN = FMN | energy order | longest FMN edge | "
             "paper rules disconnected | RFMN edges vs default | energy vs default |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in table["cells"]:
        cost = r["cost_vs_default"]
        lines.append(f"| {r['axis']} | {r['value']} | {r['best_hop_per_edge']} | "
                     f"{r['rfmn_equals_fmn']} | {r['energy_order']} | "
                     f"{r['longest_FMN_edge_max']:.3f} | "
                     f"{r['paper_rules_disconnected']}/{r['trials']} | "
                     f"{_fmt(cost['edges'])} | {_fmt(cost['energy_uni'])} |")
    lines += ["", "Paired intervals per variant (mean difference [95 % interval]):", ""]
    for r in table["cells"]:
        parts = [f"{p['comparison']}: {p['mean']:.3g} [{p['ci95'][0]:.3g}, {p['ci95'][1]:.3g}]"
                 for claim in ("best_hop_per_edge", "energy_order")
                 for p in r["paired"][claim]]
        lines.append(f"- {r['axis']}={r['value']}: " + "; ".join(parts))
    return lines + [""]


def render_markdown(report: dict) -> str:
    lines = ["# Claims of the paper vs our measurements", "",
             "Generated by `fmnbench reproduce claims` (do not edit). "
             f"{report['trials']} trials of N = {report['n_points']} uniform points "
             f"(seed {report['seed']}); Euclidean efficiency "
             + ("exact" if not report["euclidean_sources"] else
                f"estimated from {report['euclidean_sources']} sources per trial") + ".", "",
             *_readings_summary(report), "",
             "Efficiency follows the paper's words and networkx (`global_efficiency`): the "
             "mean of 1/d over unordered pairs. The paper's equation (1) as printed, "
             "C(N,2)^-1 times a sum over ordered pairs j != k, is exactly twice that; every "
             "comparison here is a ratio or a difference between families, so the factor "
             "changes no verdict.", "",
             "| claim | verdict | same verdict in every variant | holds in the variants |",
             "|---|---|---|---|"]
    for c in report["claims"]:
        s = c.get("sensitivity")
        rob = "—" if not s else ("yes" if s["robust"] else
                                 "no: " + ", ".join(s["verdicts_over_variants"]))
        where = "—" if not s else (", ".join(f"{h['axis']}={h['value']}" for h in s["holds_in"])
                                   or "none")
        lines.append(f"| {c['id']} | **{c['verdict']}** | {rob} | {where} |")
    lines.append("")
    for c in report["claims"]:
        lines += [f"## {c['id']}: {c['verdict']}", "", f"> {c['quote']}", ""]
        if c.get("paired"):
            lines += [c.get("paired_note", SWEEP_PAIRED_NOTE), "",
                      "| comparison | mean difference | 95 % interval | trials | verdict |",
                      "|---|---|---|---|---|"]
            for p in c["paired"]:
                lines.append(f"| {p['comparison']} | {p['mean']:.4g} | "
                             f"[{p['ci95'][0]:.4g}, {p['ci95'][1]:.4g}] | {p['trials']} | "
                             f"{p['verdict']} |")
            lines.append("")
            if c.get("verdict_by_means"):
                lines.append(f"- verdict from the means over trials alone: "
                             f"{c['verdict_by_means']}")
        for k, v in c["measured"].items():
            if k == "table":
                lines.append("")  # a Markdown table needs a blank line before it
                lines.append("| eps | leaf size | mean leaves | Jaccard vs default | "
                             "Jaccard vs next eps |")
                lines.append("|---|---|---|---|---|")
                for r in v:
                    lines.append(f"| {r['eps']:g} | {r['leaf_size']} | {r['mean_leaves']:.1f} | "
                                 f"{r['jaccard_vs_default']:.3f} | "
                                 f"{_fmt(r['jaccard_vs_next_eps'])} |")
                lines.append("")
            elif k == "rows_seconds":
                lines.append("")
                lines.append("| N | tree | FMN edges | FMM | Delaunay | Gabriel |")
                lines.append("|---|---|---|---|---|---|")
                for r in v:
                    lines.append("| " + " | ".join(_fmt(r.get(x)) for x in (
                        "n", "tree", "fmn", "fmm", "delaunay", "gabriel")) + " |")
                lines.append("")
            elif isinstance(v, dict):
                lines.append(f"- {k}:")
                for kk, vv in v.items():
                    lines.append(f"  - {kk}: {_fmt(vv) if not isinstance(vv, dict) else ''}")
                    if isinstance(vv, dict):
                        for k3, v3 in vv.items():
                            lines.append(f"    - {k3}: {_fmt(v3)}")
            else:
                lines.append(f"- {k}: {_fmt(v)}")
        for key in ("scope", "note"):
            if c.get(key):
                lines.append(f"- {key}: {c[key]}")
        lines.append("")
    lines += _variants_markdown(report["variants"])
    return "\n".join(lines) + "\n"

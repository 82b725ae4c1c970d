"""The claims report: each claim of the paper, its words, our numbers and a verdict.

Everything here is computed (never hand-written): ``run`` writes ``claims.json`` and
``CLAIMS.md``. Inputs: the fig5/fig6 trial sweep (reused from its cache when present), small
extra studies (connectivity of the paper's rules on uniform, scenario and clustered points; the
tree across the precision table; build costs), ``results/scale/scale.json`` when present, and
sensitivity runs over what the paper leaves open (leaf size over the whole eps table, ambient
charges in the tree or not) — those only recompute RFMN, the one family that depends on the tree.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..config import CONFIG_DIR, Field, at_least, load_config, positive, resolve
from ..seeds import rng
from ..stats import combine, paired_verdict
from ..trialdata import FAMILIES, derived, stack
from . import sweep as S
from .claim_studies import (
    connectivity_study,
    cost_study,
    paper_r_study,
    tree_precision_study,
    verdict_from_fractions,
)
from .claims_report import render_markdown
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
        "verdict": verdict_from_fractions(rf[conn].mean() if conn.any() else 0.0, rf.mean()),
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
        "verdict": verdict_from_fractions(frac),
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
        "verdict": verdict_from_fractions(min(fr.values())),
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

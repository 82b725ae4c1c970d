"""Claims 1-4 of the paper from the stacked arrays of a trial sweep: the verdicts, the paired
intervals behind them and what was measured (used by the claims report and the variants
table)."""

from __future__ import annotations

import numpy as np

from ..core.seeds import rng
from ..core.stats import combine, paired_verdict
from ..core.trialdata import FAMILIES, derived
from .claim_studies import verdict_from_fractions


def _per_trial(values: np.ndarray, sel: np.ndarray) -> np.ndarray:
    """One number per trial: the mean over the radii ``sel`` of a (trials, r) array."""
    return values[:, sel].mean(axis=1) if sel.any() else values.mean(axis=1)


def paired_claims(data: dict, seed: int, families=FAMILIES) -> dict:
    """The paired comparisons behind claims 1, 3 and 4: per trial (same points, different
    families), the mean over r >= the mean connectivity threshold of the difference (claim 1:
    hop efficiency per edge, RFMN minus each rival; claim 3: efficiency, RGG minus each other
    family) or of the log ratio (claim 4: efficiency per unit energy, log RFMN/RD and
    log RG/RFMN); each with a seeded 95 % bootstrap interval and a verdict. ``families``: the
    rivals of claims 1 and 3 (the paper's four, then any topology-control families of the
    sweep)."""
    rs = np.asarray(data["radii"])[0]
    sel = rs >= float(np.mean(data["threshold"]))
    streams = iter(range(10_000))

    def verdict(diffs, label):
        return paired_verdict(diffs, rng(seed, "bootstrap", next(streams)), label)

    out = {"best_hop_per_edge": [], "rgg_most_efficient": [], "energy_order": []}
    rfmn = derived(data, "RFMN", "eff_per_edge_hop")
    for f in (f for f in families if f != "RFMN"):
        out["best_hop_per_edge"].append(verdict(
            _per_trial(rfmn - derived(data, f, "eff_per_edge_hop"), sel),
            f"hop efficiency per edge: RFMN - {f}"))
    for metric in ("hop", "euclidean"):
        rgg = derived(data, "RGG", f"eff_{metric}")
        for f in (f for f in families if f != "RGG"):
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


def sweep_claims(data: dict, marginal: float, seed: int = 0, families=FAMILIES) -> dict:
    """Claims 1-4 from stacked sweep arrays (``data[key]`` of shape (trials, ...)). The
    verdicts of the comparative claims (1, 3, 4) come from :func:`paired_claims`; the
    verdicts from means over trials are kept as ``verdict_by_means``. ``families``: the rivals
    of claims 1 and 3 (default the paper's four)."""
    rs = np.asarray(data["radii"])[0]
    thr = float(np.mean(data["threshold"]))
    conn = rs >= thr
    out = {}
    # 1. best hop efficiency per edge
    means = {f: derived(data, f, "eff_per_edge_hop").mean(axis=0) for f in families}
    m = np.stack([means[f] for f in families])
    best = np.array(families)[m.argmax(axis=0)]
    wins = derived(data, "RFMN", "eff_per_edge_hop") >= np.max(np.stack(
        [derived(data, f, "eff_per_edge_hop") for f in families if f != "RFMN"]), axis=0)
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
            "mean_eff_per_edge_hop_at_r_max": {f: float(means[f][-1]) for f in families},
            "q10_q90_eff_per_edge_hop_at_r_max": {
                f: np.percentile(derived(data, f, "eff_per_edge_hop")[:, -1], [10, 90]).tolist()
                for f in families},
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
                                  for f in families if f != "RGG"]), axis=0)
        fr[metric] = float((rgg >= others * (1 - 1e-12)).mean())
    edges = {f: float(derived(data, f, "edges").mean(axis=0)[np.argmax(conn)] if conn.any()
                      else 0) for f in families}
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
    for key, comparisons in paired_claims(data, seed, families).items():
        out[key]["verdict_by_means"] = out[key]["verdict"]
        out[key]["paired"] = comparisons
        out[key]["verdict"] = combine(comparisons)
    return out



# ---- driver -------------------------------------------------------------------------------

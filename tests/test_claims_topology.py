"""CLAIMS.md's topology section: paired intervals recomputed by hand, the best-family table."""

from __future__ import annotations

import numpy as np
import pytest

from fmnbench.core.seeds import rng
from fmnbench.core.stats import bootstrap_mean_ci
from fmnbench.experiments import claims_topology as C


def _data(trials=6):
    fams = ["FMN", "FMN-star", "XTC", "RGG"]
    metrics = ["eff_hop", "eff_euclidean", "eff_hop_per_edge", "eff_euclidean_per_energy",
               "degree", "physical_degree", "interference_mean", "receiver_interference_max",
               "power", "stretch_mean", "crossings"]
    g = np.random.default_rng(3)
    values = g.random((trials, 2, len(fams), 3, len(metrics)))
    # XTC: always lower power than both FMN variants, RGG always higher
    values[:, :, 2, :, metrics.index("power")] = -1.0
    values[:, :, 3, :, metrics.index("power")] = 5.0
    return {"values": values, "r": np.array([0.1, 0.15, 0.2]), "families": fams,
            "metrics": metrics, "distributions": ["uniform", "scenario"], "r_pareto": 0.16,
            "fmn_variants": ["FMN", "FMN-star"], "n_points": 10}


def test_paired_cells_and_verdicts():
    data = _data()
    sec = C.topology_section(data, "here", seed=7)
    assert sec["r"] == 0.15 and [v["variant"] for v in sec["variants"]] == ["FMN", "FMN-star"]
    fmn = sec["variants"][0]
    assert [r["family"] for r in fmn["rows"]] == ["XTC", "RGG"]
    cell = {(c["metric"], c["distribution"]): c for c in fmn["rows"][0]["cells"]}
    assert cell[("power", "uniform")]["verdict"] == "does not hold"
    rgg = {(c["metric"], c["distribution"]): c for c in fmn["rows"][1]["cells"]}
    assert rgg[("power", "scenario")]["verdict"] == "holds"
    # the first cell recomputed: FMN minus XTC hop efficiency per edge, uniform, r index 1
    j = data["metrics"].index("eff_hop_per_edge")
    diffs = data["values"][:, 0, 0, 1, j] - data["values"][:, 0, 2, 1, j]
    mean, lo, hi = bootstrap_mean_ci(diffs, rng(7, "bootstrap", 9000))
    first = fmn["rows"][0]["cells"][0]
    assert first["mean"] == pytest.approx(mean) and first["ci95"] == pytest.approx([lo, hi])


def test_best_for_table_and_markdown():
    data = _data()
    sec = C.topology_section(data, "here", seed=7)
    power = [b for b in sec["best_for"] if b["metric"] == "power"]
    assert {b["best"] for b in power} == {"XTC"}
    assert all(b["best_fmn_rank"] == 2 for b in power)
    md = "\n".join(C.topology_markdown(sec))
    assert "Which family is best for what" in md and "| lowest power cost | uniform | XTC |" in md
    claims = C.topology_claims(sec)
    assert [c["id"] for c in claims] == ["topology_FMN", "topology_FMN-star"]
    # random metrics: some comparisons hold, not all
    assert claims[0]["verdict"] in ("holds partly", "does not hold")
    assert sec["variants"][0]["holds"] < sec["variants"][0]["comparisons"]
    assert C.topology_markdown(None) == []

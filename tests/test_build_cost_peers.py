"""The build-cost comparison against the fastest peer: scale's ``fastest_peer``, the claims'
cost study (verdict follows the fastest) and its CLAIMS.md table column."""

from __future__ import annotations

import json

import pytest

from fmnbench.experiments.claim_studies import cost_study
from fmnbench.experiments.claims_report import _fastest_cell
from fmnbench.experiments.scale import fastest_peer, load_scale_config
from fmnbench.experiments.scale import run as run_scale


def test_fastest_peer_picks_the_minimum():
    m = {"tree": 0.1, "fmn": 0.1, "delaunay": 3.0, "delaunay_triangle": 0.5, "gabriel": 4.0,
         "gabriel_kernel": 3.2, "gabriel_triangle": 0.8}
    f = fastest_peer(m)
    assert (f["delaunay_stage"], f["gabriel_stage"]) == ("delaunay_triangle", "gabriel_triangle")
    assert f["gabriel_over_tree_fmn"] == pytest.approx(4.0)
    g = fastest_peer({"tree": 0.1, "fmn": 0.1, "delaunay": 3.0, "gabriel": 4.0})
    assert (g["delaunay_stage"], g["gabriel_stage"]) == ("delaunay", "gabriel")


def _scale_json(tmp_path, triangle_s):
    res = [{"n": n, "median_s": {"tree": 0.01 * k, "fmn": 0.01 * k, "fmm": 0.05 * k,
                                 "delaunay": 0.3 * k, "gabriel": 0.5 * k,
                                 "gabriel_kernel": 0.35 * k, "delaunay_triangle": triangle_s * k,
                                 "gabriel_triangle": (triangle_s + 0.005) * k}}
           for k, n in enumerate((10_000, 100_000, 1_000_000), start=1)]
    p = tmp_path / "scale.json"
    p.write_text(json.dumps({"results": res}))
    return p


def test_cost_verdict_follows_the_fastest_peer(tmp_path):
    sw = {"eps": 0.5e-3, "seed": 0, "scenario": "scenario.toml"}
    cost, _ = cost_study(sw, [], _scale_json(tmp_path, 0.1), tmp_path)
    assert cost["verdict"] == "holds"  # 0.02 k < 0.1 k
    row = cost["measured"]["rows_seconds"][-1]
    assert row["fastest_gabriel_by"] == "gabriel_triangle"
    assert row["fastest_delaunay_by"] == "delaunay_triangle"
    assert cost["measured"]["fastest_gabriel_over_tree_plus_fmn_at_largest_n"] == \
        pytest.approx(0.105 / 0.02)
    assert "(gabriel_triangle)" in _fastest_cell(row, "gabriel")
    # a peer faster than tree + FMN turns the verdict although Qhull is slower
    cost, _ = cost_study(sw, [], _scale_json(tmp_path, 0.001), tmp_path)
    assert cost["verdict"] != "holds"


@pytest.mark.slow
def test_scale_times_the_peers(tmp_path):
    cfg = load_scale_config(n="500", repeats=1, pyfmmlib=False)
    summary = run_scale(cfg, tmp_path, progress=False)
    assert "gabriel_kernel" in summary["stages"]
    for f in summary["fastest_peer"]:
        assert f["gabriel_stage"] in ("gabriel", "gabriel_kernel", "gabriel_triangle")
        assert f["gabriel_over_tree_fmn"] > 0

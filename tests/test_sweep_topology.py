"""Topology-control families in the fig5/fig6 sweep and the variants table (issue 20)."""

import networkx as nx
import numpy as np
import pytest

import fmnbench as fb
from fmnbench.experiments import sweep as S

TINY = """
[sweep]
trials = 2
n_points = 60
r_min = 0.3
r_max = 0.9
r_count = 3
topology = {topology}
[plot]
band = "sd"
"""


def tiny(tmp_path, topology='["lmst", "xtc", "yao"]'):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY.format(topology=topology))
    return path


def test_trial_rows_are_the_families_at_each_r(tmp_path):
    from fmnbench.core.seeds import rng
    from fmnbench.motion.scenario import load_scenario

    sw = S.load_sweep_config(tiny(tmp_path))["sweep"]
    xy, _ = load_scenario(sw["scenario"]).charges()
    rs = S.radii(sw)
    t = S.compute_trial(sw, xy, 1, rs)
    pts = rng(sw["seed"], "sweep", 1).uniform(-1, 1, (sw["n_points"], 2))
    # XTC restricted to r (built once) and LMST, Yao built at r: both the family under range r
    for name, build in (("XTC", lambda r: fb.xtc(pts, r)), ("LMST", lambda r: fb.lmst(pts, r)),
                        ("YAO6", lambda r: fb.yao(pts, 6, r))):
        for j, r in enumerate(rs):
            g = build(float(r))
            assert t[f"edges_{name}"][j] == g.n_edges
            assert t[f"eff_hop_{name}"][j] == pytest.approx(
                nx.global_efficiency(g.to_networkx()), rel=1e-12)
            assert t[f"energy_uni_{name}"][j] == pytest.approx(float(np.sum(g.lengths() ** 2)))
        deg = np.bincount(build(float(t["threshold"])).edges.ravel(), minlength=len(pts))
        np.testing.assert_array_equal(t[f"degree_{name}"], np.bincount(deg))
    assert t["time_topology"] > 0


def test_default_sweep_keeps_its_cache_key(tmp_path):
    sw = S.load_sweep_config(tiny(tmp_path, "[]"))["sweep"]
    assert sw["topology"] == []
    without = {k: v for k, v in sw.items() if k != "topology"}
    assert S.store_key(sw) == S.store_key(without)
    assert S.store_key(dict(sw, topology=["xtc"])) != S.store_key(sw)


@pytest.mark.parametrize("names, msg", [('["xtc", "nope"]', "must be one of"),
                                         ('["xtc", "xtc"]', "twice")])
def test_bad_topology_names(tmp_path, names, msg):
    with pytest.raises(ValueError, match=msg):
        S.load_sweep_config(tiny(tmp_path, names))


def test_fig5_fig6_draw_the_extra_families(tmp_path):
    from fmnbench.experiments import fig5, fig6
    from fmnbench.plots import fig5 as p5
    from fmnbench.plots import fig6 as p6

    cfg = tiny(tmp_path)
    fig6_cfg = tmp_path / "f6.toml"
    fig6_cfg.write_text(f'sweep_config = "{cfg}"\n')
    fig5.run(tmp_path / "fig5", config=cfg, progress=False, cache=tmp_path / "cache")
    fig6.run(tmp_path / "fig6", config=fig6_cfg, progress=False, cache=tmp_path / "cache")
    data = np.load(tmp_path / "fig5" / "sweep.npz")
    for name in ("RGG", "RD", "RG", "RFMN", "LMST", "XTC", "YAO6"):
        assert data[f"eff_hop_{name}"].shape == (2, 3)
        assert data[f"degree_{name}"].shape[0] == 2
    csv = (tmp_path / "fig5" / "fig5_summary.csv").read_text()
    for name in ("LMST", "XTC", "YAO6"):
        assert f"\n{name},0.3,eff_per_edge_hop," in csv
    assert p5.plot(tmp_path / "fig5") and p6.plot(tmp_path / "fig6")
    assert (tmp_path / "fig6" / "fig6.png").stat().st_size > 0
    # one sweep for both figures: the same arrays
    np.testing.assert_array_equal(np.load(tmp_path / "fig6" / "sweep.npz")["edges_LMST"],
                                  data["edges_LMST"])


def test_variants_table_judges_against_the_extra_families(tmp_path):
    from fmnbench.experiments.variants import variants_table

    sw = S.load_sweep_config(tiny(tmp_path, '["xtc", "knn"]'))["sweep"]
    main = S.run_sweep(sw, tmp_path, progress=False)
    cfg = {"trials": 2, "scenarios": ["toy"], "adjacency": [], "leaf_sizes": [5],
           "cliques": [], "topology": ["xtc", "knn"]}
    table = variants_table(sw, main, cfg, 0.15, tmp_path, progress=False)
    assert table["families"] == ["RGG", "RD", "RG", "RFMN", "XTC", "KNN6"]
    for cell in table["cells"]:
        labels = [p["comparison"] for p in cell["paired"]["best_hop_per_edge"]]
        assert labels[-2:] == ["hop efficiency per edge: RFMN - XTC",
                               "hop efficiency per edge: RFMN - KNN6"]
    from fmnbench.experiments.claims_report import _variants_markdown

    md = _variants_markdown(table)
    assert md[2] == "Claims 1 and 3 are judged here against RGG, RD, RG, XTC, KNN6."
    assert md[4].startswith("| axis |")
    # the paper's table keeps its form without them
    plain = variants_table(sw, main, dict(cfg, topology=[]), 0.15, tmp_path, progress=False)
    assert "families" not in plain
    assert _variants_markdown(plain)[2].startswith("| axis |")
    assert len(plain["cells"][0]["paired"]["best_hop_per_edge"]) == 3
    with pytest.raises(ValueError, match="main sweep has no LMST"):
        variants_table(sw, main, dict(cfg, topology=["lmst"]), 0.15, tmp_path, progress=False)

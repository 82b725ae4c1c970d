"""`fmnbench reproduce`: quick runs of every figure, resuming, networkx agreement, bad input."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from fmnbench.cli.main import cli

SMALL_SWEEP = """
[sweep]
trials = 4
n_points = 80
r_min = 0.2
r_max = 0.9
r_count = 3
euclidean_sources = 0
[plot]
band = "sd"
"""


def invoke(*args):
    return CliRunner().invoke(cli, ["reproduce", *args], catch_exceptions=False)


@pytest.fixture(scope="module")
def quick_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("quick")
    for fig in ("fig1", "fig2", "fig3", "fig4", "fig5", "fig6"):
        res = invoke(fig, "--quick", "--no-progress", "--out", str(root / fig), "--cache",
                     str(root / "cache"))
        assert res.exit_code == 0, res.output
    return root


@pytest.mark.parametrize("fig", ["fig1", "fig2", "fig3", "fig4", "fig5", "fig6"])
def test_quick_outputs(quick_root, fig):
    d = quick_root / fig
    assert (d / f"{fig}.png").stat().st_size > 10_000
    assert (d / f"{fig}.pdf").exists()
    prov = json.loads((d / "provenance.json").read_text())
    assert prov["config"] and "commit_info" in prov
    assert prov["quick"] is True  # what the figure's "quick run" line is read from
    assert list(d.glob("*.npz")) and list(d.glob("*.csv"))


def test_quick_claims_and_publish(quick_root, tmp_path):
    res = invoke("claims", "--quick", "--no-progress", "--out", str(quick_root / "claims"),
                 "--cache", str(quick_root / "cache"))
    assert res.exit_code == 0, res.output
    report = json.loads((quick_root / "claims" / "claims.json").read_text())
    ids = {c["id"] for c in report["claims"]}
    assert {"best_hop_per_edge", "rfmn_equals_fmn", "rgg_most_efficient", "energy_order",
            "connected", "tree_precision", "build_cost", "fmm_linear"} <= ids
    # a quick run gives no verdict (fmm_linear: its two sizes cannot give a slope either)
    assert all(c["verdict"] == "quick: not a verdict" or c["verdict"].startswith("not measured")
               for c in report["claims"])
    assert report["quick"] is True
    assert "**Quick run (`--quick`): not a verdict.**" in (
        quick_root / "claims" / "CLAIMS.md").read_text()
    # the claims reuse the fig5/fig6 trials, in the one cache folder given
    assert len(list((quick_root / "cache").glob("sweep_*"))) == 1
    from fmnbench.publish import publish

    paths = publish(quick_root, tmp_path / "paper_figures")
    assert (tmp_path / "paper_figures" / "CLAIMS.md").exists()
    assert sum(p.endswith(".png") for p in paths) == 6


def test_fig5_fig6_share_one_sweep(quick_root):
    caches = list((quick_root / "cache").glob("sweep_*"))
    assert len(caches) == 1
    a = np.load(quick_root / "fig5" / "sweep.npz")
    b = np.load(quick_root / "fig6" / "sweep.npz")
    assert np.array_equal(a["eff_hop_RFMN"], b["eff_hop_RFMN"])


def test_resume_gives_identical_numbers(tmp_path):
    from fmnbench.experiments import fig5

    cfg = tmp_path / "small.toml"
    cfg.write_text(SMALL_SWEEP)
    fig5.run(tmp_path / "a" / "fig5", config=cfg, progress=False, max_trials=2)
    cache = next((tmp_path / "a" / "fig5" / "cache").glob("sweep_*")) / "trials"
    assert len(list(cache.glob("trial_*.npz"))) == 2
    fig5.run(tmp_path / "a" / "fig5", config=cfg, progress=False)  # resumes
    fig5.run(tmp_path / "b" / "fig5", config=cfg, progress=False)  # uninterrupted
    a = np.load(tmp_path / "a" / "fig5" / "sweep.npz")
    b = np.load(tmp_path / "b" / "fig5" / "sweep.npz")
    for k in a.files:
        if not k.startswith("time_"):
            assert np.array_equal(a[k], b[k]), k
    assert (tmp_path / "a" / "fig5" / "fig5_summary.csv").read_text() == (
        tmp_path / "b" / "fig5" / "fig5_summary.csv").read_text()


def test_sweep_efficiency_matches_networkx(tmp_path):
    import networkx as nx

    from fmnbench.core.graph import Graph
    from fmnbench.core.seeds import rng
    from fmnbench.experiments import sweep as S
    from fmnbench.graphs.fmn_rules import fmn
    from fmnbench.motion.scenario import load_scenario
    from fmnbench.tree.build import quadtree

    cfg = tmp_path / "small.toml"
    cfg.write_text(SMALL_SWEEP)
    sw = S.load_sweep_config(cfg)["sweep"]
    xy, _ = load_scenario(sw["scenario"]).charges()
    rs = S.radii(sw)
    t = S.compute_trial(sw, xy, 1, rs)
    pts = rng(sw["seed"], "sweep", 1).uniform(-1, 1, (sw["n_points"], 2))
    from fmnbench.graphs.proximity import delaunay, rgg

    g_fmn = fmn(pts, tree=quadtree(pts, eps=sw["eps"], extra_points=xy))
    full = {"RFMN": g_fmn, "RD": delaunay(pts)}
    for name, g in full.items():
        for j, r in enumerate(rs):
            keep = g.lengths() <= r
            h = Graph(pts, g.edges[keep]).to_networkx()
            want_hop = nx.global_efficiency(h)
            gw = nx.Graph(h)
            n = len(pts)
            lengths = dict(nx.all_pairs_dijkstra_path_length(gw, weight="length"))
            want_euc = sum(1 / d for s, row in lengths.items() for v, d in row.items()
                           if v != s) / (n * (n - 1))
            assert t[f"eff_hop_{name}"][j] == pytest.approx(want_hop, rel=1e-12)
            assert t[f"eff_euclidean_{name}"][j] == pytest.approx(want_euc, rel=1e-10)
            assert t[f"edges_{name}"][j] == keep.sum()
    g = rgg(pts, rs[0])
    assert t["eff_hop_RGG"][0] == pytest.approx(nx.global_efficiency(g.to_networkx()), rel=1e-12)


def test_sampled_euclidean_is_exact_mean_over_its_sources(tmp_path):
    import networkx as nx

    from fmnbench.core.graph import Graph
    from fmnbench.experiments import sweep as S

    cfg = tmp_path / "s.toml"
    cfg.write_text(SMALL_SWEEP.replace("euclidean_sources = 0", "euclidean_sources = 20"))
    sw = S.load_sweep_config(cfg)["sweep"]
    from fmnbench.metrics import path_efficiency as M

    rs = np.random.default_rng(0)
    pts = rs.uniform(-1, 1, (60, 2))
    from fmnbench.graphs.proximity import delaunay

    g = delaunay(pts)
    src = np.arange(0, 60, 3).astype(np.int32)
    est = S._graph_metrics(pts, g.edges, M, src)["eff_euclidean"]
    h = Graph(pts, g.edges).to_networkx()
    tot = sum(1 / d for s in src for v, d in nx.single_source_dijkstra_path_length(
        h, int(s), weight="length").items() if v != s)
    assert est == pytest.approx(tot / (len(src) * 59), rel=1e-10)
    assert sw["euclidean_sources"] == 20


@pytest.mark.parametrize("args, msg", [
    (["fig99"], "unknown figure"),
    (["fig5", "--trials", "0"], "trials"),
    (["fig1", "--config", "nonexistent.toml"], "does not exist"),
])
def test_bad_input_one_line_error(args, msg):
    res = CliRunner().invoke(cli, ["reproduce", *args])
    assert res.exit_code == 2
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("Error: ") and msg in lines[0], res.output


@pytest.mark.parametrize("text, key", [("[sweep]\nbogus = 1\n", "sweep.bogus"),
                                       ("[sweep]\ntrials = 'many'\n", "sweep.trials"),
                                       ("n_robots = 1.5\n", "n_robots")])
def test_bad_config_key(tmp_path, text, key):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    fig = "fig1" if "n_robots" in text else "fig5"
    res = CliRunner().invoke(cli, ["reproduce", fig, "--config", str(p), "--out",
                                   str(tmp_path / "o"), "--no-progress"])
    assert res.exit_code == 2
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and f"'{key}'" in lines[0] and str(p) in lines[0], res.output


def test_help():
    res = CliRunner().invoke(cli, ["reproduce", "--help"])
    assert res.exit_code == 0 and "fig1" in res.output and "--quick" in res.output


def test_fig7_quick_tracks_every_family(tmp_path):
    res = invoke("fig7", "--quick", "--no-progress", "--out", str(tmp_path / "f7"))
    assert res.exit_code == 0, res.output
    # the drawing phase after the computation is announced before it starts
    assert res.output.index("fig7: computed; drawing its figures from the saved data") \
        < res.output.index(" s -> ")  # the summary line "fig7: 12.3 s -> OUT (...)"
    d = np.load(tmp_path / "f7" / "dynamics.npz")
    summary = json.loads((tmp_path / "f7" / "summary.json").read_text())
    for f in summary["families"]:
        surv = d[f"survival_{f}"]
        assert np.isnan(surv[0]) and ((surv[1:] >= 0) & (surv[1:] <= 1)).all()
        assert d[f"lifetime_{f}"].sum() > 0 and (np.diff(d[f"km_s_{f}"]) <= 0).all()
    assert (tmp_path / "f7" / "fig7.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "f7" / "provenance.json").read_text())["quick"] is True

"""``fmnbench reproduce topology``: a tiny run, its numbers against direct calls, resuming."""

from __future__ import annotations

import json

import numpy as np
import pytest

import fmnbench as fb
from fmnbench.core.config import CONFIG_DIR
from fmnbench.experiments import topology as T
from fmnbench.plots import topology as P


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    root = tmp_path_factory.mktemp("topology")
    cfg = (CONFIG_DIR / "topology.toml").read_text()
    cfg = cfg.replace('scenario = "scenario.toml"',
                      f'scenario = "{CONFIG_DIR / "scenario.toml"}"')
    path = root / "topology.toml"
    path.write_text(cfg.replace("n_points = 150", "n_points = 60").replace("r_count = 4",
                                                                              "r_count = 2"))
    res = T.run(root / "out", config=path, quick=True, trials=2, progress=False)
    return root, path, res["summary"]


def test_saved_arrays_match_direct_computation(tiny):
    root, path, summary = tiny
    data = np.load(root / "out" / "topology.npz")
    values, rs = data["values"], data["r"]
    assert json.loads((root / "out" / "provenance.json").read_text())["quick"] is True
    assert values.shape == (2, 2, len(T.FAMILIES), 2, len(T.METRICS))
    cfg = T.load_topology_config(path, quick=True)
    from fmnbench.motion.scenario import load_scenario

    gen_pts, gen = T._streams(cfg, "uniform", 1)
    pts = T._points(load_scenario(cfg["scenario"]), "uniform", 60, gen_pts)
    sources = np.sort(gen.choice(60, size=32, replace=False)).astype(np.int32)
    r = float(rs[1])
    for fam, g in (("XTC", fb.restrict(fb.xtc(pts), r)), ("YAO6", fb.yao(pts, 6, r)),
                   ("LMST", fb.lmst(pts, r)), ("RGG", fb.rgg(pts, r))):
        row = values[1, 0, T.FAMILIES.index(fam), 1]
        get = dict(zip(T.METRICS, row))
        assert get["edges"] == g.n_edges
        assert get["power"] == pytest.approx(fb.power_cost(g))
        assert get["crossings"] == fb.crossings(g)
        assert get["interference_max"] == fb.interference(g).max()
        assert get["eff_hop"] == pytest.approx(fb.efficiency(g, "hop", sources=sources)[0])
        assert get["eff_euclidean_per_edge"] == pytest.approx(
            fb.efficiency(g, "euclidean", sources=sources)[0] / g.n_edges)
    # RGG is its own stretch reference (0 where no pair is connected)
    own = values[:, :, T.FAMILIES.index("RGG"), :, T.METRICS.index("stretch_max")]
    assert np.isin(own, [0.0, 1.0]).all() and (own == 1).any()
    assert json.loads((root / "out" / "summary.json").read_text())["trials"] == 2


def test_rerun_resumes_to_the_same_numbers(tiny):
    root, path, summary = tiny
    before = np.load(root / "out" / "topology.npz")["values"]
    T.run(root / "out", config=path, quick=True, trials=2, progress=False)
    assert np.array_equal(np.load(root / "out" / "topology.npz")["values"], before, equal_nan=True)


def test_pareto_figure_is_drawn(tiny):
    root, _, _ = tiny
    paths = P.plot(root / "out")
    assert any(p.endswith(".png") for p in paths)
    x = np.array([1.0, 2.0, 3.0, 1.5])
    y = np.array([1.0, 3.0, 2.0, 0.5])
    assert P._front(x, y) == [0, 1]


@pytest.mark.slow
def test_processes_give_the_serial_numbers(tiny, tmp_path):
    from fmnbench.core.executors import ExecutorSpec

    root, path, _ = tiny
    T.run(tmp_path / "p", config=path, quick=True, trials=2, progress=False,
          executor=ExecutorSpec("processes", workers=2))
    assert np.array_equal(np.load(tmp_path / "p" / "topology.npz")["values"],
                          np.load(root / "out" / "topology.npz")["values"], equal_nan=True)

"""A motion run's recorded metrics: the sampled hop efficiency on every ``efficiency_every``-th
recorded configuration (the same bits as ``efficiency(graph, sources=sample)``), components,
closest pair and churn against independent computations of the same configurations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from fmnbench.metrics import path_efficiency as M
from fmnbench.motion.linkstats import edge_keys
from fmnbench.motion.recording import run_motion
from fmnbench.motion.scenario import load_scenario, scenario_robots
from fmnbench.motion.simulation import MotionParams, load_motion_config


def _run(n=300, steps=7, every=3, exact_max=50, sources=40):
    sc = load_scenario()
    seen = []
    run = run_motion(sc, scenario_robots(sc, 1, n), MotionParams(), steps=steps, seed=1,
                     efficiency_exact_max=exact_max, efficiency_sources=sources,
                     efficiency_every=every,
                     on_record=lambda rec, res: seen.append((dict(rec), res)))
    return run, seen


def test_sampled_efficiency_every_kth_record_and_the_last():
    run, seen = _run()
    assert [r["step"] for r in run.records] == list(range(8))
    due = {0, 3, 6, 7}
    prev = None
    for rec, res in seen:
        g = res.graph
        if rec["step"] in due:
            est, se = M.efficiency(g, "hop", sources=run.sample)
            assert rec["efficiency_hop"] == est and rec["efficiency_hop_se"] == se
            assert rec["efficiency_sources"] == 40
        else:
            assert math.isnan(rec["efficiency_hop"]) and math.isnan(rec["efficiency_hop_se"])
            assert rec["efficiency_sources"] == 0
        assert rec["n_components"] == M.n_components(g)
        d, _ = cKDTree(res.positions).query(res.positions, k=2)
        assert rec["min_robot_distance"] == pytest.approx(d[:, 1].min(), rel=1e-15)
        assert rec["edge_max"] == pytest.approx(g.lengths().max(), rel=1e-15)
        assert rec["edge_mean"] == pytest.approx(g.lengths().mean(), rel=1e-13)
        keys = edge_keys(g.edges, g.n_nodes)
        if prev is not None:
            assert rec["edges_kept"] == len(np.intersect1d(prev, keys))
        prev = keys


def test_exact_efficiency_ignores_efficiency_every():
    run, seen = _run(n=120, steps=4, every=3, exact_max=5000)
    assert run.sample is None
    for rec, res in seen:
        assert rec["efficiency_hop"] == M.efficiency(res.graph, "hop")


def test_same_seed_same_records():
    a, _ = _run(steps=3)
    b, _ = _run(steps=3)
    for ra, rb in zip(a.records, b.records):
        for k in ("efficiency_hop", "n_components", "min_robot_distance", "edge_mean"):
            assert ra[k] == rb[k] or (math.isnan(ra[k]) and math.isnan(rb[k]))


def test_efficiency_every_is_checked():
    with pytest.raises(ValueError, match="efficiency_every"):
        load_motion_config(efficiency_every=0)
    sc = load_scenario()
    with pytest.raises(ValueError, match="efficiency_every"):
        run_motion(sc, scenario_robots(sc, 0, 10), steps=2, efficiency_every=0)


def test_churn_with_record_every_is_against_the_step_before(tmp_path):
    """``--record-every 2``: a recorded step's churn compares its FMN with the previous step's
    (not recorded), read back from the animation's saved graphs of every step."""
    sc = load_scenario()
    steps = 6
    run = run_motion(sc, scenario_robots(sc, 2, 250), MotionParams(), steps=steps, seed=2,
                     record_every=2, efficiency_exact_max=10, trajectory_dir=tmp_path,
                     graph_steps=range(steps + 1))
    with np.load(tmp_path / "frames.npz") as z:
        ptr, edges = z["edge_ptr"], z["edges"].astype(np.int64)
        per_step = {int(k): edges[ptr[i]:ptr[i + 1]] for i, k in enumerate(z["steps"])}
    assert [r["step"] for r in run.records] == [0, 2, 4, 6]
    assert math.isnan(run.records[0]["edges_kept"])
    for r in run.records[1:]:
        now = set(edge_keys(per_step[r["step"]], 250).tolist())
        before = set(edge_keys(per_step[r["step"] - 1], 250).tolist())
        assert r["edges_kept"] == len(now & before)
        assert r["edges_added"] == len(now - before)
        assert r["edges_removed"] == len(before - now)
        assert r["edge_jaccard"] == len(now & before) / len(now | before)
    with np.load(tmp_path / "trajectories.npz") as z:
        assert list(z["steps"]) == [0, 2, 4, 6] and z["positions"].shape == (4, 250, 2)


def test_a_run_stopped_early_keeps_its_frames(tmp_path):
    sc = load_scenario()

    def stop(rec, res):
        if rec["step"] == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_motion(sc, scenario_robots(sc, 3, 120), MotionParams(), steps=5, seed=3,
                   trajectory_dir=tmp_path, on_record=stop)
    with np.load(tmp_path / "trajectories.npz") as z:
        assert list(z["steps"]) == [0, 1, 2]
        assert z["positions"].shape == (3, 120, 2) and z["frozen"].shape == (3, 120)
        assert np.isfinite(z["positions"]).all()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trajectories.npz"]

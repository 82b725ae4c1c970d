"""Motion: convergence, monotone potential, obstacle avoidance, determinism, FMM vs direct,
bad input and the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fmnbench.motion.linkstats import churn, edge_keys
from fmnbench.motion.recording import read_records_csv, record_steps, run_motion
from fmnbench.motion.scenario import Scenario
from fmnbench.motion.simulation import MotionParams, Simulation, load_motion_config

TWO_PI = 2 * np.pi


def _one_goal(q=-5.0, at=(0.2, -0.1)):
    return Scenario.from_charges(np.array([at]), np.array([q]), bounds=(-1.0, 1.0))


def _robots(n, seed=0, lo=-0.95, hi=0.95):
    return np.random.default_rng(seed).uniform(lo, hi, size=(n, 2))


def _obstacle_scene():
    """A goal above, three positive point charges in a row between it and the robots below."""
    obs = np.array([[-0.15, 0.2], [0.0, 0.2], [0.15, 0.2]])
    pos = np.vstack([[0.0, 0.8], obs])
    q = np.array([-4.0, 0.4, 0.4, 0.4])
    rng = np.random.default_rng(3)
    x0 = np.column_stack([rng.uniform(-0.5, 0.5, 120), rng.uniform(-0.9, -0.4, 120)])
    return Scenario.from_charges(pos, q, bounds=(-1.0, 1.0)), obs, x0


@pytest.mark.parametrize("mode", ["damped", "gradient"])
def test_one_goal_no_obstacles_every_robot_converges(mode):
    amb = _one_goal()
    p = MotionParams(dt=0.05, damping=1.0, max_speed=1.0, goal_radius=0.05, mode=mode)
    run = run_motion(amb, _robots(60), p, steps=120, record_every=20)
    sim = run.simulation
    assert sim.frozen.all()
    d = np.hypot(*(sim.x - amb.goals_xy[0]).T)
    assert d.max() <= 0.05 + 1e-12
    fr = [r["at_goal_fraction"] for r in run.records]
    assert fr[-1] == 1.0 and all(b >= a for a, b in zip(fr, fr[1:], strict=False))
    # FMN stays a connected graph (bridge rule) on every recorded step
    assert all(r["n_components"] == 1 for r in run.records)


def test_gradient_flow_never_increases_phi():
    from fmnbench.multipole.driver import direct

    # one goal and one distant obstacle; exact phi (direct sum) along the FMM-driven flow
    pos = np.array([[0.2, -0.1], [-0.6, 0.6]])
    q = np.array([-3.0, 0.5])
    amb = Scenario.from_charges(pos, q, bounds=(-1.0, 1.0))
    p = MotionParams(dt=0.002, mode="gradient", max_speed=0.5, goal_radius=0.05, eps=1e-6)
    sim = Simulation(amb, _robots(80, seed=1), p)

    def phi_exact(x):
        return -direct(pos, q, targets=x, grad=False)[0] / TWO_PI

    prev = phi_exact(sim.x)
    for _ in range(60):
        sim.advance()
        cur = phi_exact(sim.x)
        assert np.all(cur <= prev + 1e-12), float((cur - prev).max())
        prev = cur


def test_obstacles_and_repulsion_keep_distance():
    amb, obs, x0 = _obstacle_scene()
    core = 0.1  # stated core radius of each obstacle charge (closest approach seen: ~0.25)
    kw = dict(dt=0.02, damping=3.0, max_speed=0.5, goal_radius=0.05, eps=1e-6)
    p = MotionParams(robots_repel=True, robot_charge=0.01, **kw)
    sim = Simulation(amb, x0, p)
    from scipy.spatial import cKDTree

    d0 = cKDTree(x0).query(x0, k=2)[0][:, 1].min()
    mins, core_min = [], np.inf
    for _ in range(120):
        sim.evaluate()
        sim.advance()
        dd = np.sqrt(((sim.x[:, None, :] - obs[None]) ** 2).sum(-1)).min()
        core_min = min(core_min, dd)
        mins.append(cKDTree(sim.x).query(sim.x, k=2)[0][:, 1].min())
    assert core_min > core
    # stated bound: robots never come closer than half their initial smallest spacing
    assert min(mins) >= 0.5 * d0
    # and repulsion matters: without it the smallest spacing ends up smaller
    sim2 = Simulation(amb, x0, MotionParams(robots_repel=False, **kw))
    for _ in range(120):
        sim2.advance()
    assert cKDTree(sim2.x).query(sim2.x, k=2)[0][:, 1].min() < mins[-1]


def test_deterministic_for_a_seed():
    from fmnbench.motion.scenario import load_scenario, scenario_robots

    sc = load_scenario()
    p = MotionParams(robots_repel=True)
    a = run_motion(sc, scenario_robots(sc, 7, 300), p, steps=15, record_every=5, seed=7)
    b = run_motion(sc, scenario_robots(sc, 7, 300), p, steps=15, record_every=5, seed=7)
    assert np.array_equal(a.simulation.x, b.simulation.x)
    assert np.array_equal(a.last.graph.edges, b.last.graph.edges)
    keys = [k for k in a.records[0] if not k.endswith("_s")]
    for ra, rb in zip(a.records, b.records, strict=True):
        for k in keys:
            assert ra[k] == rb[k] or (np.isnan(ra[k]) and np.isnan(rb[k])), k


@pytest.mark.parametrize("repel, hysteresis", [(False, 0.0), (True, 0.0), (False, 0.25)])
def test_fmm_forces_match_direct_sum(repel, hysteresis):
    """Also with the stable FMN, whose stable tree (tracked root, split hysteresis) the FMM
    then runs on from the second step."""
    from fmnbench.motion.scenario import load_scenario, scenario_robots
    from fmnbench.multipole.driver import direct

    sc = load_scenario()
    p = MotionParams(eps=1e-6, robots_repel=repel, robot_charge=0.01, hysteresis=hysteresis)
    sim = Simulation(sc, scenario_robots(sc, 2, 400), p)
    for _ in range(3):
        res = sim.evaluate()
        amb = sim.scenario
        src, q = amb.charges_xy, amb.charges_q
        if repel:
            src = np.vstack([src, sim.x])
            q = np.concatenate([q, np.full(sim.n, 0.01)])
        pot, g = direct(src, q, targets=sim.x)
        f_exact = g / TWO_PI
        err = np.abs(res.force - f_exact).max() / np.abs(f_exact).max()
        assert err < 1e-5
        assert np.abs(res.phi + pot / TWO_PI).max() < 1e-5 * max(1.0, np.abs(pot).max())
        sim.advance(res.force)
    # the FMN of each step is built on the FMM's own tree
    assert res.graph.meta["tree"] is not None
    assert np.array_equal(res.graph.meta["tree"].vertices, res.positions)
    assert (res.graph.meta["tree"].previous_root is not None) == (hysteresis > 0)


def test_churn_and_records_helpers():
    assert record_steps(10, 3) == [0, 3, 6, 9, 10]
    a = edge_keys(np.array([[0, 1], [0, 2], [1, 2]]), 3)
    b = edge_keys(np.array([[0, 1], [1, 2]]), 3)
    c = churn(a, b)
    assert (c["kept"], c["added"], c["removed"]) == (2, 0, 1)
    assert c["jaccard"] == pytest.approx(2 / 3) and c["survival"] == pytest.approx(2 / 3)
    assert np.isnan(churn(None, b)["jaccard"])


@pytest.mark.parametrize("kw", [dict(dt=0.0), dict(dt=-0.1), dict(dt=float("nan")),
                                dict(max_speed=0.0), dict(damping=-1.0), dict(mode="leapfrog"),
                                dict(eps=0.0)])
def test_bad_params(kw):
    with pytest.raises(ValueError):
        MotionParams(**kw)


def test_bad_steps_and_robots():
    amb = _one_goal()
    with pytest.raises(ValueError, match="steps"):
        run_motion(amb, _robots(5), MotionParams(), steps=0)
    with pytest.raises(ValueError, match="record_every"):
        run_motion(amb, _robots(5), MotionParams(), steps=2, record_every=0)
    with pytest.raises(ValueError, match="outside the box"):
        Simulation(amb, np.array([[0.0, 0.0], [1.5, 0.0]]))
    with pytest.raises(ValueError, match="NaN"):
        Simulation(amb, np.array([[0.0, 0.0], [np.nan, 0.0]]))
    with pytest.raises(ValueError):
        Simulation(amb, np.zeros((0, 2)))
    with pytest.raises(ValueError, match="baseline"):
        run_motion(amb, _robots(5), MotionParams(), steps=1, baseline="delaunay")


def _cfg(tmp_path, **kw):
    from fmnbench.core.config import CONFIG_DIR

    body = {"scenario": str(CONFIG_DIR / "scenario.toml"), "robots": 40, "steps": 6,
            "animation_frames": 3, **kw}
    lines = []
    for k, v in body.items():
        lines.append(f"{k} = {json.dumps(v) if not isinstance(v, bool) else str(v).lower()}")
    path = tmp_path / "motion.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("args, needle", [
    (["--dt", "0"], "dt"), (["--dt", "-1"], "dt"), (["--steps", "0"], "steps"),
    (["--robots", "0"], "robots"), (["--record-every", "0"], "record"),
])
def test_cli_bad_input_one_line_error(tmp_path, args, needle):
    from click.testing import CliRunner

    from fmnbench.cli.main import cli

    r = CliRunner().invoke(cli, ["motion", "--config", str(_cfg(tmp_path)), "--out",
                                 str(tmp_path / "o"), "--no-progress", *args])
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("Error: ") and needle in lines[0]


def test_cli_bad_config_value(tmp_path):
    from click.testing import CliRunner

    from fmnbench.cli.main import cli

    r = CliRunner().invoke(cli, ["motion", "--config", str(_cfg(tmp_path, mode="leapfrog")),
                                 "--out", str(tmp_path / "o"), "--no-progress"])
    assert r.exit_code == 2
    assert r.output.strip().startswith("Error: ") and "mode" in r.output


def test_cli_small_run_writes_everything(tmp_path):
    from click.testing import CliRunner

    from fmnbench.cli.main import cli

    out = tmp_path / "out"
    r = CliRunner().invoke(cli, ["motion", "--config", str(_cfg(tmp_path)), "--out", str(out),
                                 "--steps", "5", "--baseline", "gabriel", "--seed", "3",
                                 "--no-progress"])
    assert r.exit_code == 0, r.output
    for name in ("trajectories.npz", "metrics.csv", "summary.json", "provenance.json",
                 "metrics_over_time.png", "metrics_over_time.pdf", "final_frame.png",
                 "final_frame.pdf", "motion.gif"):
        assert (out / name).exists() and (out / name).stat().st_size > 0, name
    assert not (out / "positions.npy").exists()  # memmaps consolidated and removed
    # the slow figure/GIF phase is announced before it starts (before the summary line)
    said = r.output.index("writing figures and GIF (metrics_over_time, final_frame, motion.gif "
                          "of 3 frames; --no-plots skips them)")
    assert said < r.output.index("motion: N=40")
    with np.load(out / "trajectories.npz") as z:
        assert z["positions"].shape == (6, 40, 2)
        assert list(z["steps"]) == [0, 1, 2, 3, 4, 5]
        assert np.allclose(z["positions"][-1], z["final_positions"], atol=1e-6)
    cols = read_records_csv(out / "metrics.csv")
    assert len(cols["step"]) == 6
    assert np.isfinite(cols["gabriel_s"]).all() and np.isfinite(cols["gabriel_jaccard"][1:]).all()
    summ = json.loads((out / "summary.json").read_text())
    assert summ["first_step_s"] > 0 and summ["median_warm_step_s"] > 0
    assert summ["median_warm_gabriel_s"] > 0 and summ["gabriel_over_fmn_rebuild"] > 0
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["seed"] == 3 and prov["config"]["steps"] == 5
    cfg = load_motion_config(_cfg(tmp_path), steps=5)
    assert cfg["steps"] == 5 and cfg["robots"] == 40


def test_motion_fmn_keeps_the_paper_leaf_size():
    # the FMM would pick its own (larger) leaf size; the motion tree serves the FMN, so it
    # keeps FMMLIB2D's table value, the same FMN as one built from scratch
    from fmnbench.graphs.fmn_rules import fmn
    from fmnbench.tree.build import leaf_size_for_eps

    x = _robots(400, seed=5)
    sim = Simulation(_one_goal(), x, MotionParams(eps=0.5e-6))
    res = sim.evaluate()
    assert res.graph.meta["tree"].leaf_size == leaf_size_for_eps(0.5e-6) == 15
    fresh = fmn(x, eps=0.5e-6, extra_points=_one_goal().charges_xy)
    assert np.array_equal(res.graph.edges, fresh.edges)

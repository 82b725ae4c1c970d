"""Simulation.advance (whole-array numpy) against a robot-by-robot reference of the rules in
fmnbench.motion.simulation's docstring, value for value (the same IEEE operations per robot,
so the same bits), in both modes, with walls, goals and frozen robots."""

from __future__ import annotations

import numpy as np
import pytest

from fmnbench.motion.scenario import Scenario, load_scenario, scenario_robots
from fmnbench.motion.simulation import MotionParams, Simulation


def _reference_step(x, v, frozen, force, p: MotionParams, goals, bounds):
    """One step robot by robot (numpy float64 scalars: np.hypot is the same libm call)."""
    x, v, frozen = x.copy(), v.copy(), frozen.copy()
    new_x, new_v = x.copy(), v.copy()
    moving = ~frozen
    for i in range(len(x)):
        if p.mode == "damped":
            vi = (v[i] + (p.dt / p.mass) * force[i]) / (1.0 + p.dt * p.damping / p.mass)
        else:
            vi = force[i].copy()
        speed = np.hypot(vi[0], vi[1])
        if speed > p.max_speed:
            vi = vi * (p.max_speed / speed)
        if not moving[i]:
            vi = np.zeros(2)
        xi = x[i] + p.dt * vi
        if bounds is not None:
            lo, hi = bounds
            for a in range(2):
                if xi[a] < lo:
                    xi[a], vi[a] = 2 * lo - xi[a], -vi[a]
                elif xi[a] > hi:
                    xi[a], vi[a] = 2 * hi - xi[a], -vi[a]
                xi[a] = min(max(xi[a], lo), hi)
        new_x[i], new_v[i] = xi, vi
    r = p.goal_radius
    for c in goals:  # goals in order: a robot frozen by one is not moved by a later one
        for i in np.flatnonzero(moving):
            if frozen[i]:
                continue
            a, d = x[i], new_x[i] - x[i]
            dd = d[0] * d[0] + d[1] * d[1]
            t = (((c - a)[0] * d[0] + (c - a)[1] * d[1]) / dd) if dd > 0 else 0.0
            t = min(max(t, 0.0), 1.0)
            closest = a + t * d
            e = closest - c
            if e[0] ** 2 + e[1] ** 2 <= r * r:
                new_x[i], frozen[i] = closest, True
    new_v[frozen] = 0.0
    return new_x, new_v, frozen


@pytest.mark.parametrize("mode", ["damped", "gradient"])
def test_advance_matches_the_robot_by_robot_rules(mode):
    sc = load_scenario()
    p = MotionParams(mode=mode, dt=0.05, goal_radius=0.06)  # long steps: walls and goals hit
    sim = Simulation(sc, scenario_robots(sc, 3, 400), p)
    assert _steps_match_the_reference(sim, p, sc, np.random.default_rng(4), 25) > 0


def _steps_match_the_reference(sim, p, sc, rng, steps: int) -> int:
    """``steps`` advances of ``sim`` checked against :func:`_reference_step`, bit for bit;
    returns how many robots the goals froze (the goal rule exercised when > 0)."""
    hits = 0
    for _ in range(steps):
        res = sim.evaluate()
        force = res.force * rng.uniform(0.5, 4.0, (sim.n, 1))  # some over the speed limit
        want = _reference_step(sim.x, sim.v, sim.frozen, force, p, sc.goals_xy, sc.bounds)
        before = sim.frozen.sum()
        sim.advance(force)
        assert np.array_equal(sim.x, want[0]) and np.array_equal(sim.v, want[1])
        assert np.array_equal(sim.frozen, want[2])
        hits += sim.frozen.sum() - before
    return hits


def test_advance_reflects_off_the_walls_and_freezes_on_segments():
    sc = Scenario.from_charges(np.array([[0.5, 0.0]]), np.array([-1.0]), bounds=(-1.0, 1.0))
    p = MotionParams(mode="gradient", dt=0.1, max_speed=5.0, goal_radius=0.01)
    x = np.array([[0.9, 0.0], [0.0, 0.0], [-0.95, 0.3]])
    sim = Simulation(sc, x, p)
    force = np.array([[3.0, 0.0], [10.0, 0.0], [-2.0, 0.0]])  # out, through the goal, out
    want = _reference_step(sim.x, sim.v, sim.frozen, force, p, sc.goals_xy, sc.bounds)
    sim.advance(force)
    assert np.array_equal(sim.x, want[0]) and np.array_equal(sim.frozen, want[2])
    assert sim.x[0, 0] == pytest.approx(2 * 1.0 - 1.2) and sim.v[0, 0] < 0  # reflected
    assert sim.frozen.tolist() == [False, True, False]  # passed within 0.01 of the goal
    assert sim.x[1].tolist() == [0.5, 0.0] and sim.v[1].tolist() == [0.0, 0.0]
    assert sim.x[2, 0] == pytest.approx(-2.0 + 1.15)


def test_advance_on_threads_matches_the_robot_by_robot_rules(monkeypatch):
    """The threaded blocks (taken at a million robots) forced on 400 robots: same bits."""
    import fmnbench.motion.simulation as S
    from fmnbench.core import row_blocks

    monkeypatch.setattr(S, "ADVANCE_THREAD_BLOCK", 16)  # 25 blocks of 16 robots
    monkeypatch.setattr(row_blocks, "block_workers", lambda: 3)
    sc = load_scenario()
    p = MotionParams(mode="damped", dt=0.05, goal_radius=0.06)
    sim = Simulation(sc, scenario_robots(sc, 5, 400), p)
    assert _steps_match_the_reference(sim, p, sc, np.random.default_rng(6), 15) > 0


def test_advance_on_threads_refuses_non_finite_positions_and_changes_nothing(monkeypatch):
    import fmnbench.motion.simulation as S
    from fmnbench.core import row_blocks

    monkeypatch.setattr(S, "ADVANCE_THREAD_BLOCK", 8)
    monkeypatch.setattr(row_blocks, "block_workers", lambda: 2)
    sc = load_scenario()
    sim = Simulation(sc, scenario_robots(sc, 1, 64), MotionParams(mode="gradient"))
    x0, frozen0 = sim.x.copy(), sim.frozen.copy()
    force = np.zeros((64, 2))
    force[50] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        sim.advance(force)
    assert np.array_equal(sim.x, x0) and np.array_equal(sim.frozen, frozen0)
    assert sim.step_index == 0


@pytest.mark.parametrize("threaded", [False, True])
def test_for_blocks_covers_every_row_once_in_order(monkeypatch, threaded):
    from fmnbench.core import row_blocks

    monkeypatch.setattr(row_blocks, "block_workers", lambda: 3)
    seen = np.zeros(1003, int)

    def mark(rows):
        seen[rows] += 1
        return rows.start

    starts = row_blocks.for_blocks(mark, 1003, 100, threaded)
    assert starts == list(range(0, 1003, 100)) and np.all(seen == 1)
    assert row_blocks.for_blocks(mark, 0, 100, threaded) == []
    with pytest.raises(ValueError, match="block must be >= 1"):
        row_blocks.for_blocks(mark, 10, 0, threaded)


def test_for_blocks_raises_the_first_blocks_error_after_all_blocks_ran(monkeypatch):
    from fmnbench.core import row_blocks

    monkeypatch.setattr(row_blocks, "block_workers", lambda: 2)
    ran = []

    def fail(rows):
        ran.append(rows.start)
        if rows.start in (30, 70):
            raise KeyError(rows.start)

    with pytest.raises(KeyError) as err:
        row_blocks.for_blocks(fail, 100, 10)
    assert err.value.args == (30,) and sorted(ran) == list(range(0, 100, 10))


def test_for_blocks_works_in_a_forked_child_of_a_process_that_used_its_threads(monkeypatch):
    import multiprocessing as mp

    from fmnbench.core import row_blocks

    monkeypatch.setattr(row_blocks, "block_workers", lambda: 2)
    assert row_blocks.for_blocks(lambda r: r.start, 40, 5) == list(range(0, 40, 5))
    with mp.get_context("fork").Pool(1) as pool:
        assert pool.apply(_blocks_in_child) == list(range(0, 40, 5))


def _blocks_in_child():
    from fmnbench.core import row_blocks

    row_blocks.block_workers = lambda: 2
    return row_blocks.for_blocks(lambda r: r.start, 40, 5)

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
    rng = np.random.default_rng(4)
    hits = 0
    for _ in range(25):
        res = sim.evaluate()
        force = res.force * rng.uniform(0.5, 4.0, (sim.n, 1))  # some over the speed limit
        want = _reference_step(sim.x, sim.v, sim.frozen, force, p, sc.goals_xy, sc.bounds)
        before = sim.frozen.sum()
        sim.advance(force)
        assert np.array_equal(sim.x, want[0]) and np.array_equal(sim.v, want[1])
        assert np.array_equal(sim.frozen, want[2])
        hits += sim.frozen.sum() - before
    assert hits > 0  # the goal rule was exercised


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

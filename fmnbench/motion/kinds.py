"""Kinds of motion for judging how networks keep their links: each a generator of
:class:`fmnbench.motion.trajectories.Frame` s from one root seed.

* ``drift``: uniform points in [-1, 1]^2, each step a common drift plus Gaussian noise;
* ``converge``: the toy scenario's robots descending the potential to the goals
  (:class:`fmnbench.motion.Simulation`; the scenario's charges shape the FMN tree, as in
  ``fmnbench motion``: :func:`extra_points`);
* ``crossing``: two flows crossing at right angles (half the points move +x, half +y), noise;
* ``rotation``: rigid rotation about the origin, noise;
* ``breathing``: expansion and contraction about the origin (scale 1 +- 0.3, period
  :data:`PERIOD` steps: the rim moves about ``STEP`` a step), noise (a random walk);
* ``pedestrians``: the corridor of :mod:`fmnbench.motion.pedestrians` (agents enter and
  leave; ``n`` is ignored, about 90 agents).
"""

from __future__ import annotations

import numpy as np

from .trajectories import Frame

KINDS = ("drift", "converge", "crossing", "rotation", "breathing", "pedestrians")
NOISE = 0.005
STEP = 0.01
PERIOD = 120


def frames(kind: str, n: int, steps: int, seed: int = 0):
    """``steps + 1`` frames of ``n`` agents (ids 0..n-1) of motion ``kind``."""
    if kind not in KINDS:
        raise ValueError(f"motion kind must be one of {', '.join(KINDS)}; got {kind!r}")
    if kind == "pedestrians":
        from .pedestrians import Corridor, simulate

        for f, ids, xy in simulate(steps + 1, seed, Corridor(rate=3.0)):
            yield Frame(f, ids, xy)
        return
    if kind == "converge":
        yield from _converge(n, steps, seed)
        return
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    x0 = rng.uniform(-1, 1, (n, 2))
    ids = np.arange(n, dtype=np.int64)
    x = x0.copy()
    half = np.arange(n) < n // 2
    walk = np.zeros_like(x)
    for k in range(steps + 1):
        yield Frame(k, ids, x.copy())
        noise = rng.normal(0, NOISE, x.shape)
        if kind == "drift":
            x = x + STEP * np.array([1.0, 0.5]) / np.hypot(1.0, 0.5) + noise
        elif kind == "crossing":
            x = x + np.where(half[:, None], [STEP, 0.0], [0.0, STEP]) + noise
        elif kind == "rotation":
            a = STEP  # radians per step: the rim moves ~STEP * 1.4
            c, s = np.cos(a), np.sin(a)
            x = x @ np.array([[c, s], [-s, c]]) + noise
        else:  # breathing
            walk = walk + noise
            x = x0 * (1 + 0.3 * np.sin(2 * np.pi * (k + 1) / PERIOD)) + walk


def extra_points(kind: str):
    """The ambient points that shape the FMN tree for ``kind`` (the scenario's charges for
    ``converge``), else None."""
    if kind != "converge":
        return None
    from .scenario import load_scenario

    return load_scenario().charges_xy


def _converge(n: int, steps: int, seed: int):
    from .scenario import load_scenario, scenario_robots
    from .simulation import MotionParams, Simulation

    sc = load_scenario()
    sim = Simulation(sc, scenario_robots(sc, seed, n), MotionParams())
    ids = np.arange(n, dtype=np.int64)
    for k in range(steps + 1):
        res = sim.evaluate()
        yield Frame(k, ids, res.positions)
        sim.advance(res.force)

"""A small pedestrian model (social-force-like, our own) that writes recorded-style trajectories:
two groups walk through a corridor in opposite directions, entering at one end and leaving at
the other, so agents come and go.

Each agent i has a preferred velocity ``v0 e_i`` (``e_i`` = +x for the eastbound group, -x for
the westbound), relaxes to it with time constant ``tau``, and is pushed by every other agent
within ``cutoff`` with the force ``A exp(-(d - 2 radius) / B)`` along the line between them,
and by the two walls (``y = 0`` and ``y = width``) the same way. Semi-implicit Euler with time
step ``dt``, speeds capped at ``1.5 v0``. New agents enter at a rate of ``rate`` per second per
group at a uniform random height (skipped when the entrance is occupied); an agent leaves once
past the far end. Ids are given in order of entry. All randomness from one root seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Corridor:
    length: float = 20.0  # m
    width: float = 4.0
    v0: float = 1.3  # m/s
    tau: float = 0.5  # s
    strength: float = 2.0  # A, m/s^2
    range_b: float = 0.3  # B, m
    radius: float = 0.25  # m
    cutoff: float = 2.0  # m
    dt: float = 0.1  # s (one frame)
    rate: float = 1.5  # agents per second per group


def simulate(frames: int, seed: int = 0, corridor: Corridor | None = None, warmup: int = 100):
    """``frames`` frames after ``warmup`` unrecorded ones: yields ``(frame, ids, xy)`` with ids
    sorted."""
    from scipy.spatial import cKDTree

    c = corridor or Corridor()
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    x = np.zeros((0, 2))
    v = np.zeros((0, 2))
    heading = np.zeros(0)
    ids = np.zeros(0, np.int64)
    next_id = 0
    for step in range(warmup + frames):
        # arrivals: Poisson per group, placed at the entrance if there is room
        for sign, x0 in ((1.0, 0.0), (-1.0, c.length)):
            for _ in range(rng.poisson(c.rate * c.dt)):
                p = np.array([x0, rng.uniform(c.radius, c.width - c.radius)])
                if len(x) and np.hypot(*(x - p).T).min() < 2 * c.radius:
                    continue
                x = np.vstack([x, p])
                v = np.vstack([v, [sign * c.v0, 0.0]])
                heading = np.append(heading, sign)
                ids = np.append(ids, next_id)
                next_id += 1
        if len(x):
            f = (np.column_stack([heading * c.v0, np.zeros(len(x))]) - v) / c.tau
            if len(x) > 1:
                pairs = cKDTree(x).query_pairs(c.cutoff, output_type="ndarray")
                if len(pairs):
                    d = x[pairs[:, 0]] - x[pairs[:, 1]]
                    dist = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-9)
                    push = c.strength * np.exp(-(dist - 2 * c.radius) / c.range_b)
                    fij = d / dist[:, None] * push[:, None]
                    np.add.at(f, pairs[:, 0], fij)
                    np.add.at(f, pairs[:, 1], -fij)
            for wall, sign in ((0.0, 1.0), (c.width, -1.0)):
                gap = np.maximum(np.abs(x[:, 1] - wall), 1e-9)
                f[:, 1] += sign * c.strength * np.exp(-(gap - c.radius) / c.range_b)
            v = v + c.dt * f
            speed = np.hypot(v[:, 0], v[:, 1])
            cap = np.minimum(1.0, 1.5 * c.v0 / np.maximum(speed, 1e-12))
            v = v * cap[:, None]
            x = x + c.dt * v
            x[:, 1] = np.clip(x[:, 1], 0.0, c.width)
            out = (x[:, 0] < -0.5) | (x[:, 0] > c.length + 0.5)
            x, v, heading, ids = x[~out], v[~out], heading[~out], ids[~out]
        if step >= warmup:
            yield step - warmup, ids.copy(), x.copy()


def write_text(path, frames: int, seed: int = 0, corridor: Corridor | None = None) -> int:
    """The trajectories as ``id frame x y`` rows (PeTrack's layout, metres, 4 decimals),
    grouped by frame; returns the number of rows."""
    n = 0
    c = corridor or Corridor()
    with open(path, "w") as fh:
        fh.write(f"# fmnbench pedestrian model (fmnbench.motion.pedestrians), seed {seed}: "
                 f"two groups in a {c.length:g} m x {c.width:g} m corridor, dt {c.dt:g} s\n")
        fh.write("# id frame x y\n")
        for frame, ids, xy in simulate(frames, seed, c):
            for i, (a, b) in zip(ids.tolist(), xy.tolist()):
                fh.write(f"{i} {frame} {a:.4f} {b:.4f}\n")
                n += 1
    return n

"""The paper's toy scenario (Figure 1): goals, obstacles and robots in ``[-1, 1]^2``.

Sign convention (paper §2): a charge ``q`` at ``x0`` contributes ``-q V(|x - x0|)`` with
``V(r) = (1/2pi) log r`` to the potential ``phi``; goals carry negative charges (``phi -> -inf``
there: attractive), obstacles positive ones (repulsive), and robots move along ``-grad phi``.
The FMM (:func:`fmnbench.fmm`) returns the raw kernel sum ``sum_j q_j log|x - y_j|``, hence

    phi = -(1/2pi) * fmm.potential,    grad phi = -(1/2pi) * fmm.gradient.

Random streams: every random draw descends from one root seed through
:class:`numpy.random.SeedSequence`; :func:`stream` gives the child for a named purpose and,
optionally, a trial index (``SeedSequence(seed).spawn(...)[purpose].spawn(...)[trial]``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .config import CONFIG_DIR, Field, at_least, in_unit, load_config, positive

#: Named purposes of the random streams; the index is the spawn key under the root seed.
PURPOSES = ("scenario_robots", "sweep", "claims_uniform", "claims_scenario", "claims_clustered",
            "claims_tree", "claims_scale")

DEFAULT_SCENARIO = CONFIG_DIR / "scenario.toml"

SCHEMA = {
    "name": Field("str", "scenario"),
    "bounds": Field("xy", [-1.0, 1.0]),
    "robots": {
        "n": Field("int", 1000, at_least(1)),
        "top_fraction": Field("float", 0.8, in_unit),
    },
    "goals": [{
        "xy": Field("xy"),
        "q": Field("float", check=lambda q: None if q < 0 else f"goals need q < 0; got {q}"),
    }],
    "obstacles": [{
        "shape": Field("str", choices=("segment", "disc", "point")),
        "start": Field("xy", [0.0, 0.0]),
        "end": Field("xy", [0.0, 0.0]),
        "center": Field("xy", [0.0, 0.0]),
        "radius": Field("float", 0.1, positive),
        "n": Field("int", 1, at_least(1)),
        "q_total": Field("float", check=lambda q: None if q > 0 else f"obstacles need q_total > 0; "
                                                                     f"got {q}"),
    }],
}


def stream(seed: int, purpose: str, trial: int | None = None) -> np.random.SeedSequence:
    """The SeedSequence of ``purpose`` (one of :data:`PURPOSES`), and of its ``trial``-th child."""
    if purpose not in PURPOSES:
        raise ValueError(f"unknown random stream purpose {purpose!r}")
    # SeedSequence(seed, spawn_key=(p, t)) is exactly SeedSequence(seed).spawn(..)[p].spawn(..)[t]
    key = (PURPOSES.index(purpose),) if trial is None else (PURPOSES.index(purpose), int(trial))
    return np.random.SeedSequence(int(seed), spawn_key=key)


def rng(seed: int, purpose: str, trial: int | None = None) -> np.random.Generator:
    return np.random.default_rng(stream(seed, purpose, trial))


def _obstacle_points(ob: dict) -> np.ndarray:
    n = ob["n"]
    if ob["shape"] == "segment":
        t = (np.arange(n) + 0.5) / n
        a, b = np.asarray(ob["start"]), np.asarray(ob["end"])
        return a + t[:, None] * (b - a)
    if ob["shape"] == "disc":
        # Vogel's sunflower: evenly spread, deterministic points filling the disc.
        k = np.arange(n) + 0.5
        rad = ob["radius"] * np.sqrt(k / n)
        ang = k * np.pi * (3.0 - np.sqrt(5.0))
        return np.asarray(ob["center"]) + np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])
    return np.tile(np.asarray(ob["center"]), (n, 1))  # "point": n coincident charges


@dataclass
class Scenario:
    """Goals (negative charges), obstacles (positive charges) and the robot distribution."""

    goals_xy: np.ndarray
    goals_q: np.ndarray
    obstacles_xy: np.ndarray
    obstacles_q: np.ndarray
    bounds: tuple = (-1.0, 1.0)
    n_robots: int = 1000
    top_fraction: float = 0.8
    name: str = "scenario"
    robots: np.ndarray | None = None
    config: dict = field(default_factory=dict)

    def charges(self):
        """All ambient charges: ``(positions (M, 2), q (M,))``, goals first."""
        xy = np.concatenate([self.goals_xy, self.obstacles_xy]).reshape(-1, 2)
        q = np.concatenate([self.goals_q, self.obstacles_q])
        return np.ascontiguousarray(xy, dtype=np.float64), np.ascontiguousarray(q, dtype=np.float64)

    def sample_robots(self, n: int | None = None, rng: np.random.Generator | None = None):
        """``n`` robots from ``top_fraction U(top half) + (1 - top_fraction) U(bottom half)``:
        each robot picks its half with a Bernoulli draw, then a uniform point in it."""
        n = self.n_robots if n is None else int(n)
        if n < 0:
            raise ValueError(f"n must be >= 0; got {n}")
        rng = np.random.default_rng() if rng is None else rng
        lo, hi = self.bounds
        mid = (lo + hi) / 2
        top = rng.random(n) < self.top_fraction
        x = rng.uniform(lo, hi, n)
        u = rng.random(n)
        y = np.where(top, mid + u * (hi - mid), lo + u * (mid - lo))
        return np.column_stack([x, y])

    def potential_and_gradient(self, points, eps: float = 0.5e-6, leaf_size=None):
        """``(phi, grad_phi, fmm_result)`` at ``points`` from the ambient charges, via the FMM
        (sources = charges, targets = points; ``fmm_result.tree`` is the tree of the points with
        the charges as extra points, ready for :func:`fmnbench.network.fmn`)."""
        from .multipole import fmm

        xy, q = self.charges()
        res = fmm(xy, q, targets=np.asarray(points, dtype=np.float64), eps=eps, grad=True,
                  leaf_size=leaf_size, return_tree=True, return_timings=True)
        scale = -1.0 / (2.0 * np.pi)
        return scale * np.asarray(res.potential), scale * np.asarray(res.gradient), res

    def potential_direct(self, points):
        """``(phi, grad_phi)`` by direct summation (the exact oracle)."""
        from .multipole import direct

        xy, q = self.charges()
        pot, grad = direct(xy, q, targets=np.asarray(points, dtype=np.float64), grad=True)
        scale = -1.0 / (2.0 * np.pi)
        return scale * np.asarray(pot), scale * np.asarray(grad)


def load_scenario(path=None) -> Scenario:
    """Read a scenario TOML (default ``configs/scenario.toml``)."""
    path = Path(path) if path is not None else DEFAULT_SCENARIO
    cfg = load_config(path, SCHEMA)
    lo, hi = cfg["bounds"]
    if not lo < hi:
        raise ValueError(f"{path}: key 'bounds': need lower < upper; got {cfg['bounds']}")
    if not cfg["goals"]:
        raise ValueError(f"{path}: key 'goals': at least one goal is needed")
    gxy = np.array([g["xy"] for g in cfg["goals"]], dtype=np.float64).reshape(-1, 2)
    gq = np.array([g["q"] for g in cfg["goals"]], dtype=np.float64)
    oxy, oq = [], []
    for ob in cfg["obstacles"]:
        pts = _obstacle_points(ob)
        oxy.append(pts)
        oq.append(np.full(len(pts), ob["q_total"] / len(pts)))
    oxy = np.concatenate(oxy) if oxy else np.zeros((0, 2))
    oq = np.concatenate(oq) if oq else np.zeros(0)
    allxy = np.concatenate([gxy, oxy])
    if ((allxy < lo) | (allxy > hi)).any():
        raise ValueError(f"{path}: charges must lie inside bounds {cfg['bounds']}")
    return Scenario(gxy, gq, oxy, oq, (lo, hi), cfg["robots"]["n"], cfg["robots"]["top_fraction"],
                    cfg["name"], None, cfg)


def scenario_robots(scenario: Scenario, seed: int, n: int | None = None) -> np.ndarray:
    """The scenario's robots for root ``seed`` (the ``scenario_robots`` stream)."""
    return scenario.sample_robots(n, rng(seed, "scenario_robots"))

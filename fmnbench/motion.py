"""Robots moving in the artificial potential of goals and obstacles, with the FMN rebuilt each step.

Potential (paper §2, sign convention of :mod:`fmnbench.scenario`): a charge ``q`` at ``x0``
contributes ``-q/(2 pi) log|x - x0|`` to ``phi``; goals are negative charges (minima), obstacles
positive ones. The FMM returns the raw kernel sum ``sum_j q_j log|x - y_j|`` and its gradient, so

    phi = -fmm.potential / (2 pi),    force = -grad phi = +fmm.gradient / (2 pi).

Dynamics (``mode``):

* ``"damped"``: ``m x'' = -grad phi - gamma x'`` integrated by semi-implicit (symplectic) Euler
  with the damping treated implicitly, then a speed limit::

      v <- (v + dt F / m) / (1 + dt gamma / m);   v <- v * min(1, v_max / |v|);   x <- x + dt v

  (the new velocity moves the robot: symplectic Euler; the implicit damping factor is
  unconditionally stable for any ``gamma dt >= 0``).
* ``"gradient"``: first-order gradient flow ``x' = -grad phi`` with the same speed limit,
  ``x <- x + dt clip(F)`` (explicit Euler; ``phi`` decreases at every robot when ``dt`` is small
  against the curvature of ``phi`` along the path).

Goals: a robot whose step segment ``[x, x + dt v]`` comes within ``goal_radius`` of a goal is
frozen at the point of that segment closest to the goal (so a fast robot cannot jump over a goal)
and never moves again (``v = 0``). Frozen robots stay graph vertices and, with
``robots_repel``, sources.

Robots as charges (``robots_repel = true``): every robot also carries the small positive charge
``robot_charge``, so robots repel each other. One FMM still does everything: sources are the
ambient charges followed by the robots, targets are the robots; a robot's own charge sits at zero
distance from itself and the FMM drops zero-distance pairs, so there is no self-force. The tree
is ``quadtree(robots, extra_points=sources)``, so it serves the FMN too.

Arena: when the ambient set has ``bounds`` (the scenario's ``[lo, hi]^2``), robots must start
inside it, and a step that would leave it is reflected off the wall (that velocity component
reversed; clipping would stack robots on identical wall points).

``robot_charge`` is per robot: the robots' total charge ``N * robot_charge`` should stay well
below the goals' total ``|q|`` (default 0.002 for N = 1000 against 16 in the toy scenario), or
the robots' own field pushes the swarm away from the goals.

Per step the FMM's quad-tree is reused for the FMN (``fmn(robots, tree=result.tree)``), so the
network costs only its edge rules on top of the FMM. :func:`fmnbench.motion_run.run_motion`
records, on every ``record_every``-th configuration (and the last), the metrics listed in its
``RECORD_FIELDS``.
Hop efficiency is exact up to ``efficiency_exact_max`` robots; above that it is the unbiased
estimate of :func:`fmnbench.metrics.efficiency` from ``efficiency_sources`` source vertices drawn
once per run (the same sample every step, from ``SeedSequence([seed, 0x6d6f74696f6e])``: common
random numbers, so changes over time are not sampling noise) with its standard error.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from .config import CONFIG_DIR, Field, at_least, load_config, positive, resolve
from .validate import as_charges, as_points, check_eps

TWO_PI = 2.0 * math.pi
MODES = ("damped", "gradient")
BASELINES = ("none", "gabriel")
DEFAULT_CONFIG = CONFIG_DIR / "motion.toml"
#: Seed-sequence entropy tag for the efficiency source sample ("motion" in hex).
_SAMPLE_TAG = 0x6D6F74696F6E


def _nonneg(x):
    return None if x >= 0 else f"must be >= 0; got {x}"


SCHEMA = {
    "scenario": Field("str", "scenario.toml",
                      help="scenario TOML (relative to this file or configs/)"),
    "robots": Field("int", 1000, at_least(1)),
    "steps": Field("int", 200, at_least(1)),
    "dt": Field("float", 0.02, positive),
    "mass": Field("float", 1.0, positive),
    "damping": Field("float", 2.0, _nonneg),
    "eps": Field("float", 0.5e-3, lambda e: None if 0 < e < 1 else f"must be in (0, 1); got {e}"),
    "seed": Field("int", 0),
    "mode": Field("str", "damped", choices=MODES),
    "robots_repel": Field("bool", False),
    "robot_charge": Field("float", 0.002, positive),
    "goal_radius": Field("float", 0.03, _nonneg),
    "max_speed": Field("float", 0.5, positive),
    "record_every": Field("int", 1, at_least(1)),
    "baseline": Field("str", "none", choices=BASELINES),
    "efficiency_exact_max": Field("int", 5000, at_least(0)),
    "efficiency_sources": Field("int", 200, at_least(2)),
    "animation_frames": Field("int", 100, at_least(0)),
}


def load_motion_config(path=None, **overrides) -> dict:
    """Read ``configs/motion.toml`` (or ``path``), validate it, apply non-None ``overrides``
    (re-validated), and resolve the scenario path (``cfg["scenario_path"]``)."""
    from .config import validate

    path = Path(path) if path is not None else DEFAULT_CONFIG
    cfg = load_config(path, SCHEMA)
    over = {k: v for k, v in overrides.items() if v is not None}
    unknown = sorted(set(over) - set(SCHEMA))
    if unknown:
        raise ValueError(f"unknown motion option {unknown[0]!r}")
    cfg = validate({**cfg, **over}, SCHEMA, f"{path} (with overrides)")
    cfg["scenario_path"] = str(resolve(cfg["scenario"], path))
    return cfg


# ---- ambient charges ---------------------------------------------------------------------------


@dataclass
class Ambient:
    """Fixed charges (goals < 0, obstacles > 0) and, optionally, the arena ``[lo, hi]^2``."""

    positions: np.ndarray  # (M, 2)
    charges: np.ndarray  # (M,)
    goals: np.ndarray  # (G, 2) goal centres
    bounds: tuple | None = None
    name: str = "ambient"

    @classmethod
    def from_charges(cls, positions, charges, bounds=None, goals=None, name="ambient"):
        """A plain charge set; goals default to the negative charges' positions."""
        pos = as_points(positions, "ambient positions")
        q = as_charges(charges, len(pos), "ambient charges")
        g = pos[q < 0] if goals is None else as_points(goals, "goals")
        if bounds is not None:
            lo, hi = (float(b) for b in bounds)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ValueError(f"bounds must be finite with lower < upper; got {bounds}")
            bounds = (lo, hi)
        return cls(pos, q, np.ascontiguousarray(g.reshape(-1, 2)), bounds, name)

    @classmethod
    def from_scenario(cls, scenario):
        pos, q = scenario.charges()
        return cls.from_charges(pos, q, scenario.bounds, scenario.goals_xy, scenario.name)

    @property
    def obstacles(self) -> np.ndarray:
        return self.positions[self.charges > 0]

    def phi(self, points, eps: float = 0.5e-6):
        """``phi`` of the ambient charges at ``points`` (via the FMM)."""
        from .multipole import fmm

        return -np.asarray(fmm(self.positions, self.charges, targets=as_points(points),
                               eps=eps, grad=False).potential) / TWO_PI


# ---- parameters --------------------------------------------------------------------------------


@dataclass(frozen=True)
class MotionParams:
    dt: float = 0.02
    mass: float = 1.0
    damping: float = 2.0
    eps: float = 0.5e-3
    mode: str = "damped"
    robots_repel: bool = False
    robot_charge: float = 0.002
    goal_radius: float = 0.03
    max_speed: float = 0.5
    leaf_size: int | None = None

    def __post_init__(self):
        def real(name, lo=None, strict=True):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise ValueError(f"{name} must be a real number; got {v!r}")
            v = float(v)
            if not math.isfinite(v):
                raise ValueError(f"{name} must be finite; got {v}")
            if lo is not None and (v <= lo if strict else v < lo):
                raise ValueError(f"{name} must be {'>' if strict else '>='} {lo}; got {v}")
            object.__setattr__(self, name, v)

        real("dt", 0.0)
        real("mass", 0.0)
        real("damping", 0.0, strict=False)
        real("goal_radius", 0.0, strict=False)
        real("max_speed", 0.0)
        real("robot_charge", 0.0)
        object.__setattr__(self, "eps", check_eps(self.eps))
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}; got {self.mode!r}")
        if not isinstance(self.robots_repel, (bool, np.bool_)):
            raise ValueError(f"robots_repel must be true or false; got {self.robots_repel!r}")

    @classmethod
    def from_config(cls, cfg: dict) -> MotionParams:
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in cfg.items() if k in names})


def check_steps(steps, name="steps") -> int:
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)):
        raise ValueError(f"{name} must be an integer >= 1; got {steps!r}")
    if steps < 1:
        raise ValueError(f"{name} must be >= 1; got {steps}")
    return int(steps)


# ---- one simulation ----------------------------------------------------------------------------


@dataclass
class StepResult:
    """The configuration ``x_k`` evaluated: forces, potential, tree, FMN and stage timings."""

    step: int
    positions: np.ndarray  # (N, 2) x_k (a copy)
    phi: np.ndarray  # (N,) phi at the robots (ambient + robots when robots_repel)
    force: np.ndarray  # (N, 2) -grad phi
    graph: object  # fmnbench Graph (FMN of x_k)
    timings: dict = field(default_factory=dict)  # fmm, tree, fmn (seconds)


class Simulation:
    """State ``(x, v, frozen)`` of N robots in an :class:`Ambient` potential.

    :meth:`evaluate` runs one FMM at the current positions (tree reused for the FMN);
    :meth:`advance` moves the robots one ``dt`` with the forces of the last evaluation.
    """

    def __init__(self, ambient: Ambient, robots, params: MotionParams | None = None,
                 velocities=None):
        if not isinstance(ambient, Ambient):
            if isinstance(ambient, tuple) and len(ambient) == 2:
                ambient = Ambient.from_charges(*ambient)
            else:  # a Scenario
                ambient = Ambient.from_scenario(ambient)
        self.ambient = ambient
        self.params = params or MotionParams()
        x = as_points(robots, "robots")
        if len(x) < 1:
            raise ValueError("need at least one robot")
        if ambient.bounds is not None:
            lo, hi = ambient.bounds
            out = ((x < lo) | (x > hi)).any(axis=1)
            if out.any():
                i = int(np.flatnonzero(out)[0])
                raise ValueError(f"{int(out.sum())} robot(s) outside the box [{lo}, {hi}]^2 "
                                 f"(first at row {i}: {x[i].tolist()})")
        self.x = x.copy()
        self.v = np.zeros_like(self.x) if velocities is None else as_points(velocities,
                                                                            "velocities").copy()
        if self.v.shape != self.x.shape:
            raise ValueError(f"velocities must have shape {self.x.shape}; got {self.v.shape}")
        self.frozen = np.zeros(len(self.x), dtype=bool)
        self._freeze_inside()
        self.step_index = 0
        self._last: StepResult | None = None
        if self.params.robots_repel:
            self._sources = np.concatenate([ambient.positions, self.x])
            self._q = np.concatenate([ambient.charges,
                                      np.full(len(self.x), self.params.robot_charge)])
        else:
            self._sources, self._q = ambient.positions, ambient.charges

    @property
    def n(self) -> int:
        return len(self.x)

    def _freeze_inside(self):
        g, r = self.ambient.goals, self.params.goal_radius
        if len(g) == 0:
            return
        for c in g:
            d2 = (self.x[:, 0] - c[0]) ** 2 + (self.x[:, 1] - c[1]) ** 2
            hit = d2 <= r * r
            self.frozen |= hit
        self.v[self.frozen] = 0.0

    def evaluate(self) -> StepResult:
        """FMM forces and FMN at the current positions (``x_k``)."""
        from .multipole import fmm
        from .network import fmn

        p = self.params
        if p.robots_repel:
            self._sources[len(self.ambient.positions):] = self.x
        t0 = time.perf_counter()
        res = fmm(self._sources, self._q, targets=self.x, eps=p.eps, grad=True,
                  leaf_size=p.leaf_size, return_tree=True, return_timings=True)
        t1 = time.perf_counter()
        g = fmn(self.x, tree=res.tree)
        t2 = time.perf_counter()
        tree_s = float(res.timings.get("tree", 0.0))
        timings = {"fmm": (t1 - t0) - tree_s, "tree": tree_s, "fmn": t2 - t1}
        force = np.asarray(res.gradient) / TWO_PI
        phi = -np.asarray(res.potential) / TWO_PI
        out = StepResult(self.step_index, self.x.copy(), phi, force, g, timings)
        self._last = out
        return out

    def advance(self, force=None):
        """One step of the dynamics (module docstring) with ``force`` (default: the last
        :meth:`evaluate`'s)."""
        p = self.params
        if force is None:
            if self._last is None or self._last.step != self.step_index:
                self.evaluate()
            force = self._last.force
        moving = ~self.frozen
        if p.mode == "damped":
            v = (self.v + (p.dt / p.mass) * force) / (1.0 + p.dt * p.damping / p.mass)
        else:
            v = np.array(force, dtype=np.float64, copy=True)
        speed = np.hypot(v[:, 0], v[:, 1])
        over = speed > p.max_speed
        if over.any():
            v[over] *= (p.max_speed / speed[over])[:, None]
        v[~moving] = 0.0
        new = self.x + p.dt * v
        if self.ambient.bounds is not None:
            lo, hi = self.ambient.bounds
            low, high = new < lo, new > hi
            if low.any() or high.any():
                # Reflect off the walls (velocity component reversed). Clipping instead would
                # pile robots onto identical wall/corner points: coincident vertices make
                # depth-capped leaves and quadratic FMN cliques.
                new = np.where(low, 2 * lo - new, np.where(high, 2 * hi - new, new))
                v = np.where(low | high, -v, v)
                np.clip(new, lo, hi, out=new)  # only for a step longer than the box
        if not np.isfinite(new).all():
            raise ValueError(f"robot positions became non-finite at step {self.step_index} "
                             "(dt too large?)")
        # Goals: freeze a robot whose step segment passes within goal_radius of a goal.
        r = p.goal_radius
        g = self.ambient.goals
        if len(g) and moving.any():
            idx = np.flatnonzero(moving)
            a, b = self.x[idx], new[idx]
            d = b - a
            dd = np.einsum("ij,ij->i", d, d)
            for c in g:
                ac = c - a
                safe = np.where(dd > 0, dd, 1.0)
                t = np.where(dd > 0, np.einsum("ij,ij->i", ac, d) / safe, 0.0)
                t = np.clip(t, 0.0, 1.0)
                closest = a + t[:, None] * d
                hit = ((closest - c) ** 2).sum(axis=1) <= r * r
                hit &= ~self.frozen[idx]
                if hit.any():
                    new[idx[hit]] = closest[hit]
                    self.frozen[idx[hit]] = True
            v[self.frozen] = 0.0
        self.x = new
        self.v = v
        self.step_index += 1

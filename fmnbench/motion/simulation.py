"""Robots moving in the artificial potential of goals and obstacles, with the FMN rebuilt each step.

Potential: the ambient charges of a :class:`fmnbench.motion.scenario.Scenario` (its module
holds the paper's sign convention, :func:`fmnbench.motion.scenario.phi_from_sums`); the force
is ``-grad phi``.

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

Arena: when the scenario has ``bounds`` (the scenario's ``[lo, hi]^2``), robots must start
inside it, and a step that would leave it is reflected off the wall (that velocity component
reversed; clipping would stack robots on identical wall points).

``robot_charge`` is per robot: the robots' total charge ``N * robot_charge`` should stay well
below the goals' total ``|q|`` (default 0.002 for N = 1000 against 16 in the toy scenario), or
the robots' own field pushes the swarm away from the goals.

Per step the FMM's quad-tree is reused for the FMN (``fmn(robots, tree=result.tree)``), so the
network costs only its edge rules on top of the FMM. :func:`fmnbench.motion.recording.run_motion`
records, on every ``record_every``-th configuration (and the last), the metrics listed in its
``RECORD_FIELDS``.
Hop efficiency is exact up to ``efficiency_exact_max`` robots; above that it is the unbiased
estimate of :func:`fmnbench.metrics.efficiency` from ``efficiency_sources`` source vertices drawn
once per run (the same sample every step, from ``SeedSequence([seed, 0x6d6f74696f6e])``: common
random numbers, so changes over time are not sampling noise) with its standard error, on every
``efficiency_every``-th recorded configuration and the last. Each source costs one BFS of the
FMN (:mod:`fmnbench.metrics.step_sampling`), about 0.03-0.06 of a simulation step on 2
threads, so the defaults (48 sources every 16th recorded step) add about 3 sources' BFS, 0.1-0.15
of a step, per step; ``efficiency_every = 1`` with 200 sources (the defaults before) costs about
6-12 steps per recorded step.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from ..core.config import CONFIG_DIR, Field, at_least, in_open_unit, load_config, positive, resolve
from ..core.config import validate as validate_schema
from ..core.limits import check_memory
from ..core.validate import as_points
from .keep_connected import KEEP_SCHEMA
from .scenario import Scenario, phi_from_sums

MODES = ("damped", "gradient")
BASELINES = ("none", "gabriel")
DEFAULT_CONFIG = CONFIG_DIR / "motion.toml"
#: Robots per block of :meth:`Simulation.advance` (its numpy temporaries, about 50 bytes a
#: robot each, stay in a core's cache).
ADVANCE_BLOCK = 16384
#: Rows per block when the blocks run on several threads (``core.row_blocks``): measured at
#: 1e6 robots on 2 threads, 65536 rows 52-57 ms, 16384 75 ms, one thread 92 ms.
ADVANCE_THREAD_BLOCK = 65536
#: Seed-sequence entropy tag for the efficiency source sample ("motion" in hex).
_SAMPLE_TAG = 0x6D6F74696F6E


def _nonneg(x):
    return None if x >= 0 else f"must be >= 0; got {x}"


def _hysteresis(x):
    from ..graphs.fmn_rules import HYSTERESIS_MAX

    return (None if 0 <= x <= HYSTERESIS_MAX
            else f"must be from 0 to {HYSTERESIS_MAX:g} (0: off; 0.25 is the tuned value); got {x}")


#: The dynamics' parameters (:class:`MotionParams`); validated by this schema and nowhere else.
PARAMS_SCHEMA = {
    "dt": Field("float", 0.02, positive),
    "mass": Field("float", 1.0, positive),
    "damping": Field("float", 2.0, _nonneg),
    "eps": Field("float", 0.5e-3, in_open_unit),
    "mode": Field("str", "damped", choices=MODES),
    "robots_repel": Field("bool", False),
    "robot_charge": Field("float", 0.002, positive),
    "goal_radius": Field("float", 0.03, _nonneg),
    "max_speed": Field("float", 0.5, positive),
    "leaf_size": Field("int", 0, at_least(0), help="0: from eps by FMMLIB2D's table"),
    "hysteresis": Field("float", 0.0, _hysteresis,
                        help="0: the paper's FMN each step; 0 < h <= 1: the stable FMN "
                             "fmn(previous=last step's, hysteresis=h)"),
}

#: A motion run's config file: the run's own keys plus the dynamics' parameters.
SCHEMA = {
    "scenario": Field("str", "scenario.toml",
                      help="scenario TOML (relative to this file or the shipped configs)"),
    "robots": Field("int", 1000, at_least(1)),
    "steps": Field("int", 200, at_least(1)),
    "seed": Field("int", 0),
    "record_every": Field("int", 1, at_least(1)),
    "baseline": Field("str", "none", choices=BASELINES),
    "efficiency_exact_max": Field("int", 5000, at_least(0)),
    "efficiency_sources": Field("int", 48, at_least(2)),
    "efficiency_every": Field("int", 16, at_least(1)),
    "animation_frames": Field("int", 100, at_least(0)),
    "trajectory_dtype": Field("str", "float32", choices=("float32", "float64"),
                              help="positions in trajectories.npz; float64 lets "
                                   "`fmnbench track` rebuild the run's FMNs exactly"),
    **PARAMS_SCHEMA,
    **KEEP_SCHEMA,
}


def load_motion_config(path=None, **overrides) -> dict:
    """Read the shipped ``motion.toml`` (or ``path``), apply non-None ``overrides`` (the CLI's
    options, named like the keys), validate the result against :data:`SCHEMA` once, and resolve
    the scenario path (``cfg["scenario_path"]``)."""
    path = Path(path) if path is not None else DEFAULT_CONFIG
    cfg = load_config(path, SCHEMA, overrides)
    check_memory(cfg["robots"], "robots")
    if cfg["keep_connected"] != "none" and cfg["range"] <= 0:
        raise ValueError(f"keep_connected = {cfg['keep_connected']!r} needs a radio range "
                         "range > 0 (--range R)")
    cfg["scenario_path"] = str(resolve(cfg["scenario"], path))
    return cfg


# ---- parameters --------------------------------------------------------------------------------


@dataclass(frozen=True)
class MotionParams:
    """The dynamics' parameters (module docstring); checked against :data:`PARAMS_SCHEMA` in the
    constructor. ``leaf_size`` 0 takes the tree's leaf size from ``eps``."""

    dt: float = 0.02
    mass: float = 1.0
    damping: float = 2.0
    eps: float = 0.5e-3
    mode: str = "damped"
    robots_repel: bool = False
    robot_charge: float = 0.002
    goal_radius: float = 0.03
    max_speed: float = 0.5
    leaf_size: int = 0
    hysteresis: float = 0.0

    def __post_init__(self):
        # numpy scalars are accepted as their Python values
        values = {k: (v.item() if isinstance(v, np.generic) else v)
                  for k, v in asdict(self).items()}
        for k, v in validate_schema(values, PARAMS_SCHEMA, "motion parameters").items():
            object.__setattr__(self, k, v)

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
    """State ``(x, v, frozen)`` of N robots in the potential of a
    :class:`fmnbench.motion.scenario.Scenario`.

    :meth:`evaluate` runs one FMM at the current positions (tree reused for the FMN);
    :meth:`advance` moves the robots one ``dt`` with the forces of the last evaluation.
    """

    def __init__(self, scenario: Scenario, robots, params: MotionParams | None = None,
                 velocities=None):
        if not isinstance(scenario, Scenario):
            raise ValueError(f"scenario must be a fmnbench.motion.scenario.Scenario (use "
                             f"Scenario.from_charges for plain charges); got "
                             f"{type(scenario).__name__}")
        self.scenario = scenario
        self.params = params or MotionParams()
        x = as_points(robots, "robots")
        if len(x) < 1:
            raise ValueError("need at least one robot")
        out = scenario.outside(x)
        if out.any():
            lo, hi = scenario.bounds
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
        #: (xy, q) of extra FMM sources for the next evaluate only (the tether's link charges,
        #: :mod:`fmnbench.motion.keep_connected`), in the FMM's raw kernel units; then None.
        self.extra_charges = None
        if self.params.robots_repel:
            self._sources = np.concatenate([scenario.charges_xy, self.x])
            self._q = np.concatenate([scenario.charges_q,
                                      np.full(len(self.x), self.params.robot_charge)])
        else:
            self._sources, self._q = scenario.charges_xy, scenario.charges_q

    @property
    def n(self) -> int:
        return len(self.x)

    def _freeze_inside(self):
        g, r = self.scenario.goals_xy, self.params.goal_radius
        if len(g) == 0:
            return
        for c in g:
            d2 = (self.x[:, 0] - c[0]) ** 2 + (self.x[:, 1] - c[1]) ** 2
            hit = d2 <= r * r
            self.frozen |= hit
        self.v[self.frozen] = 0.0

    def evaluate(self) -> StepResult:
        """FMM forces and FMN at the current positions (``x_k``)."""
        from ..graphs.fmn_rules import fmn
        from ..multipole.driver import fmm
        from ..tree.build import leaf_size_for_eps

        p = self.params
        if p.robots_repel:
            self._sources[len(self.scenario.charges_q):] = self.x
        sources, q = self._sources, self._q
        if self.extra_charges is not None:
            sources = np.concatenate([sources, self.extra_charges[0]])
            q = np.concatenate([q, self.extra_charges[1]])
            self.extra_charges = None
        t0 = time.perf_counter()
        stable, tree, tree_s = {}, None, 0.0
        if p.hysteresis > 0 and self._last is not None:
            # The stable FMN's tree (tracked root, split hysteresis) grown from last step's
            # serves the FMM too: any quad-tree does for the FMM.
            from ..graphs.fmn_rules import DEFAULT_SPLIT_HYSTERESIS
            from ..tree.stable import stable_quadtree

            stable = {"previous": self._last.graph, "hysteresis": p.hysteresis}
            tree = stable_quadtree(self.x, self._last.graph.meta["tree"],
                                   DEFAULT_SPLIT_HYSTERESIS, leaf_size=p.leaf_size or None,
                                   eps=p.eps, extra_points=sources)
            tree_s = time.perf_counter() - t0
        # The FMN's leaf size (FMMLIB2D's table), not the FMM's own: the tree serves both.
        leaf_size = p.leaf_size or leaf_size_for_eps(p.eps)
        if tree is None and self._last is not None:
            # the same tree as the FMM would build
            from ..tree.build import quadtree

            tree = quadtree(self.x, leaf_size=leaf_size, eps=p.eps, extra_points=sources)
            tree_s = time.perf_counter() - t0
        res = fmm(sources, q, targets=self.x, eps=p.eps, grad=True, leaf_size=leaf_size,
                  return_tree=True, return_timings=True, tree=tree)
        t1 = time.perf_counter()
        g = fmn(self.x, tree=res.tree, **stable)
        t2 = time.perf_counter()
        tree_s += float(res.timings.get("tree", 0.0))
        timings = {"fmm": (t1 - t0) - tree_s, "tree": tree_s, "fmn": t2 - t1}
        phi, grad_phi = phi_from_sums(res.potential, res.gradient)
        force = -grad_phi
        out = StepResult(self.step_index, self.x.copy(), phi, force, g, timings)
        self._last = out
        return out

    def advance(self, force=None):
        """One step of the dynamics (module docstring) with ``force`` (default: the last
        :meth:`evaluate`'s)."""
        if force is None:
            if self._last is None or self._last.step != self.step_index:
                self.evaluate()
            force = self._last.force
        force = np.asarray(force, dtype=np.float64)
        # Blocks of robots, so that numpy's temporaries stay in cache at a million robots;
        # every rule is per robot, so the blocks give the same values, bit for bit. Nothing
        # changes until every new position is known to be finite.
        # The blocks run on Taichi's threads' worth of Python threads (core.row_blocks).
        from ..core.row_blocks import block_workers, for_blocks

        n = self.n
        # Threads pay off only for many large blocks (below, one thread over cache-sized ones).
        threaded = n >= 4 * ADVANCE_THREAD_BLOCK and block_workers() > 1
        block = ADVANCE_THREAD_BLOCK if threaded else ADVANCE_BLOCK
        new_x, new_v = np.empty_like(self.x), np.empty_like(self.v)

        def move(rows):
            new_x[rows], new_v[rows] = self._move(self.x[rows], self.v[rows], force[rows],
                                                  self.frozen[rows])
            return bool(np.isfinite(new_x[rows]).all())

        if not all(for_blocks(move, n, block, threaded)):
            raise ValueError(f"robot positions became non-finite at step "
                             f"{self.step_index} (dt too large?)")
        if len(self.scenario.goals_xy):
            for_blocks(lambda rows: self._freeze_on_segments(self.x[rows], new_x[rows],
                                                             self.frozen[rows]),
                       n, block, threaded)
        new_v[self.frozen] = 0.0
        self.x = new_x
        self.v = new_v
        self.step_index += 1

    def _move(self, x, v, force, frozen):
        """New positions and velocities of robots ``x, v`` (not frozen by goals yet), whole
        arrays without boolean gathers (frozen robots have v = 0 and compute harmlessly)."""
        p = self.params
        if p.mode == "damped":
            v = (v + (p.dt / p.mass) * force) / (1.0 + p.dt * p.damping / p.mass)
        else:
            v = np.array(force, dtype=np.float64, copy=True)
        speed = np.hypot(v[:, 0], v[:, 1])
        over = speed > p.max_speed
        if over.any():
            with np.errstate(divide="ignore", invalid="ignore"):
                scale = np.where(over, p.max_speed / speed, 1.0)  # v * 1.0 is v
            v *= scale[:, None]
        v[frozen] = 0.0
        new = x + p.dt * v
        if self.scenario.bounds is not None:
            lo, hi = self.scenario.bounds
            low, high = new < lo, new > hi
            if low.any() or high.any():
                # Reflect off the walls (velocity component reversed). Clipping instead would
                # pile robots onto identical wall/corner points: coincident vertices make
                # depth-capped leaves and quadratic FMN cliques.
                new = np.where(low, 2 * lo - new, np.where(high, 2 * hi - new, new))
                v = np.where(low | high, -v, v)
                np.clip(new, lo, hi, out=new)  # only for a step longer than the box
        return new, v

    def _freeze_on_segments(self, x, new, frozen):
        """Goals: freeze a robot not yet frozen whose step segment ``[x, new]`` passes within
        ``goal_radius`` of a goal, at the segment's point closest to it (``new`` and
        ``frozen``, views of the state, changed in place; goals in order, a robot frozen by
        one is not moved by a later one)."""
        r = self.params.goal_radius
        moving = ~frozen
        if not moving.any():
            return
        dx, dy = new[:, 0] - x[:, 0], new[:, 1] - x[:, 1]
        # a segment within r of c starts within r + its length of c (a filter only, with a
        # margin far above rounding: sqrt for the length, not the slower, exact hypot)
        reach = (r + np.sqrt(dx * dx + dy * dy)) * (1 + 1e-9) + 1e-300
        reach *= reach
        for c in self.scenario.goals_xy:
            ax, ay = c[0] - x[:, 0], c[1] - x[:, 1]
            near = np.flatnonzero((ax * ax + ay * ay <= reach) & moving)
            if not len(near):
                continue
            a, d, ac = x[near], new[near] - x[near], c - x[near]
            dd = np.einsum("ij,ij->i", d, d)
            safe = np.where(dd > 0, dd, 1.0)
            t = np.where(dd > 0, np.einsum("ij,ij->i", ac, d) / safe, 0.0)
            t = np.clip(t, 0.0, 1.0)
            closest = a + t[:, None] * d
            hit = ((closest - c) ** 2).sum(axis=1) <= r * r
            hit &= ~frozen[near]
            if hit.any():
                new[near[hit]] = closest[hit]
                frozen[near[hit]] = True

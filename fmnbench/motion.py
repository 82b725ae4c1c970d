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
network costs only its edge rules on top of the FMM. :func:`run_motion` records, on every
``record_every``-th configuration (and the last), the metrics listed in :data:`RECORD_FIELDS`.
Hop efficiency is exact up to ``efficiency_exact_max`` robots; above that it is the unbiased
estimate of :func:`fmnbench.metrics.efficiency` from ``efficiency_sources`` source vertices drawn
once per run (the same sample every step, from ``SeedSequence([seed, 0x6d6f74696f6e])``: common
random numbers, so changes over time are not sampling noise) with its standard error.
"""

from __future__ import annotations

import math
import os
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
        from .fmm import fmm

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
        from .fmm import fmm
        from .fmn import fmn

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


# ---- per-step records --------------------------------------------------------------------------

#: Columns of the per-step metrics (CSV), in order.
RECORD_FIELDS = (
    "step", "time", "n_robots", "n_edges", "n_components", "components_paper", "n_bridge_edges",
    "efficiency_hop", "efficiency_hop_se", "efficiency_sources",
    "edges_kept", "edges_added", "edges_removed", "edge_jaccard", "edge_survival",
    "edge_mean", "edge_max", "at_goal_fraction", "min_robot_distance", "phi_mean",
    "fmm_s", "tree_s", "fmn_s", "step_s",
    "gabriel_s", "gabriel_edges", "gabriel_kept", "gabriel_jaccard", "gabriel_survival",
)


def edge_keys(edges: np.ndarray, n: int) -> np.ndarray:
    """Sorted unique int64 keys ``i * n + j`` of canonical (i < j, sorted) edges."""
    e = np.asarray(edges, dtype=np.int64)
    if e.size == 0:
        return np.zeros(0, np.int64)
    return e[:, 0] * np.int64(n) + e[:, 1]


def churn(prev_keys, keys) -> dict:
    """Edge churn between two edge-key sets: kept, added, removed, Jaccard, survival
    (kept / previous). NaN-filled when there is no previous set."""
    if prev_keys is None:
        nan = float("nan")
        return dict(kept=nan, added=nan, removed=nan, jaccard=nan, survival=nan)
    kept = int(np.intersect1d(prev_keys, keys, assume_unique=True).size)
    union = len(prev_keys) + len(keys) - kept
    return dict(kept=kept, added=len(keys) - kept, removed=len(prev_keys) - kept,
                jaccard=kept / union if union else 1.0,
                survival=kept / len(prev_keys) if len(prev_keys) else 1.0)


def min_pair_distance(points) -> float:
    """Smallest distance between two robots (cKDTree); inf for fewer than two."""
    from scipy.spatial import cKDTree

    if len(points) < 2:
        return float("inf")
    d, _ = cKDTree(points).query(points, k=2)
    return float(d[:, 1].min())


def efficiency_sample(n: int, m: int, seed: int) -> np.ndarray:
    """The run's fixed source sample for the efficiency estimate (module docstring)."""
    rng = np.random.default_rng(np.random.SeedSequence([int(seed) & 0xFFFFFFFF, _SAMPLE_TAG]))
    return np.sort(rng.choice(n, size=min(m, n), replace=False)).astype(np.int64)


# ---- trajectory store --------------------------------------------------------------------------


class TrajectoryWriter:
    """Frames written to disk as the run goes, memory bounded.

    ``positions.npy`` (R, N, 2) float32 and ``frozen.npy`` (R, N) bool are ``np.memmap`` files
    preallocated for the R recorded configurations and flushed every ``flush_every`` frames;
    ``progress`` counts the frames written. :meth:`close` consolidates them, with the record
    steps, the final float64 state and the ambient charges, into ``trajectories.npz``
    (uncompressed ``np.savez``, which streams the memmaps in 16 MiB chunks) and removes the
    memmaps. An interrupted run leaves the memmaps and ``trajectory_progress.txt``.
    """

    def __init__(self, directory, n_frames: int, n: int, flush_every: int = 10):
        from numpy.lib.format import open_memmap

        self.dir = Path(directory)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.n_frames = int(n_frames)
        self.pos = open_memmap(self.dir / "positions.npy", mode="w+", dtype=np.float32,
                               shape=(self.n_frames, n, 2))
        self.frz = open_memmap(self.dir / "frozen.npy", mode="w+", dtype=np.bool_,
                               shape=(self.n_frames, n))
        self.steps = np.full(self.n_frames, -1, dtype=np.int64)
        self.count = 0
        self.flush_every = flush_every

    def write(self, step: int, positions, frozen):
        if self.count >= self.n_frames:
            raise ValueError("more frames than preallocated")
        self.pos[self.count] = positions
        self.frz[self.count] = frozen
        self.steps[self.count] = step
        self.count += 1
        if self.count % self.flush_every == 0 or self.count == self.n_frames:
            self.pos.flush()
            self.frz.flush()
            done = self.steps[:self.count].tolist()
            (self.dir / "trajectory_progress.txt").write_text(
                f"{self.count} of {self.n_frames} frames; steps {done}\n")

    def close(self, path, **extra) -> Path:
        self.pos.flush()
        self.frz.flush()
        path = Path(path)
        k = self.count
        tmp = path.with_name(path.stem + ".tmp.npz")
        np.savez(tmp, positions=self.pos[:k], frozen=self.frz[:k], steps=self.steps[:k], **extra)
        os.replace(tmp, path)
        names = [self.pos.filename, self.frz.filename]
        del self.pos, self.frz
        for f in names:
            try:
                os.remove(f)
            except OSError:  # pragma: no cover
                pass
        try:
            os.remove(self.dir / "trajectory_progress.txt")
        except OSError:
            pass
        return path


# ---- the run -----------------------------------------------------------------------------------


@dataclass
class MotionRun:
    records: list  # dicts with RECORD_FIELDS
    simulation: Simulation
    last: StepResult  # the final configuration, evaluated
    sample: np.ndarray | None  # efficiency source sample (None: exact)
    totals: dict  # summed stage seconds over all evaluated configurations
    trajectory: Path | None = None
    step_seconds: list = field(default_factory=list)  # FMM + tree + FMN of every configuration
    gabriel_seconds: list = field(default_factory=list)  # Delaunay + Gabriel rebuild, per step


def record_steps(steps: int, record_every: int) -> list[int]:
    """Configurations recorded: 0, record_every, 2 record_every, ... and always ``steps``."""
    out = list(range(0, steps + 1, record_every))
    if out[-1] != steps:
        out.append(steps)
    return out


def run_motion(ambient, robots, params: MotionParams | None = None, steps: int = 200,
               record_every: int = 1, seed: int = 0, baseline: str = "none",
               efficiency_exact_max: int = 5000, efficiency_sources: int = 200,
               trajectory_dir=None, progress=None, on_record=None) -> MotionRun:
    """Run ``steps`` steps; evaluate configurations ``x_0 .. x_steps`` (FMM + tree + FMN each);
    record metrics on :func:`record_steps`. ``trajectory_dir``: write frames there
    (:class:`TrajectoryWriter`, consolidated into ``trajectories.npz``). ``progress``: a tqdm-like
    object (``update``, ``set_postfix``). ``on_record(record, step_result)``: callback."""
    from . import metrics

    steps = check_steps(steps)
    record_every = check_steps(record_every, "record_every")
    if baseline not in BASELINES:
        raise ValueError(f"baseline must be one of {', '.join(BASELINES)}; got {baseline!r}")
    sim = Simulation(ambient, robots, params)
    n = sim.n
    rec_at = set(record_steps(steps, record_every))
    sample = None if n <= efficiency_exact_max else efficiency_sample(n, efficiency_sources, seed)
    writer = (TrajectoryWriter(trajectory_dir, len(rec_at), n) if trajectory_dir is not None
              else None)
    records = []
    totals = {"fmm": 0.0, "tree": 0.0, "fmn": 0.0, "advance": 0.0, "gabriel": 0.0, "steps": 0}
    prev_keys = prev_gab = None
    last = None
    step_seconds, gabriel_seconds = [], []
    t_start = time.perf_counter()
    try:
        for k in range(steps + 1):
            t0 = time.perf_counter()
            res = sim.evaluate()
            keys = edge_keys(res.graph.edges, n)
            ch = churn(prev_keys, keys)
            prev_keys = keys
            gab = None
            if baseline == "gabriel":
                from .baselines import gabriel

                tg = time.perf_counter()
                gg = gabriel(res.positions)
                gab_s = time.perf_counter() - tg
                gkeys = edge_keys(gg.edges, n)
                gab = dict(churn(prev_gab, gkeys), s=gab_s, edges=len(gkeys))
                prev_gab = gkeys
                totals["gabriel"] += gab_s
                gabriel_seconds.append(gab_s)
            for s in ("fmm", "tree", "fmn"):
                totals[s] += res.timings[s]
            totals["steps"] += 1
            step_seconds.append(res.timings["fmm"] + res.timings["tree"] + res.timings["fmn"])
            if k in rec_at:
                rec = _record(k, k * sim.params.dt, res, ch, gab, sim, sample, metrics)
                records.append(rec)
                if writer is not None:
                    writer.write(k, res.positions, sim.frozen)
                if on_record is not None:
                    on_record(rec, res)
            last = res
            if k < steps:
                ta = time.perf_counter()
                sim.advance(res.force)
                totals["advance"] += time.perf_counter() - ta
            if progress is not None:
                progress.update(1)
                el = time.perf_counter() - t_start
                progress.set_postfix(step_s=f"{time.perf_counter() - t0:.3f}",
                                     at_goal=f"{sim.frozen.mean():.2f}",
                                     rate=f"{(k + 1) / el:.1f}/s", refresh=False)
    finally:
        traj = None
        if writer is not None:
            extra = dict(final_positions=sim.x, final_velocities=sim.v, final_frozen=sim.frozen,
                         ambient_positions=sim.ambient.positions,
                         ambient_charges=sim.ambient.charges, goals=sim.ambient.goals,
                         dt=np.float64(sim.params.dt))
            traj = writer.close(Path(trajectory_dir) / "trajectories.npz", **extra)
    totals["wall"] = time.perf_counter() - t_start
    return MotionRun(records, sim, last, sample, totals, traj, step_seconds, gabriel_seconds)


def _record(k, t, res: StepResult, ch, gab, sim: Simulation, sample, metrics) -> dict:
    g = res.graph
    n = sim.n
    if sample is None:
        eff, se, m = metrics.efficiency(g, "hop"), 0.0, n
    else:
        eff, se = metrics.efficiency(g, "hop", sources=sample)
        m = len(sample)
    lengths = g.lengths()
    nan = float("nan")
    rec = dict(
        step=k, time=t, n_robots=n, n_edges=g.n_edges, n_components=metrics.n_components(g),
        components_paper=int(g.meta.get("components_paper", -1)),
        n_bridge_edges=int(g.meta.get("n_bridge_edges", 0)),
        efficiency_hop=float(eff), efficiency_hop_se=float(se), efficiency_sources=m,
        edges_kept=ch["kept"], edges_added=ch["added"], edges_removed=ch["removed"],
        edge_jaccard=ch["jaccard"], edge_survival=ch["survival"],
        edge_mean=float(lengths.mean()) if len(lengths) else nan,
        edge_max=float(lengths.max()) if len(lengths) else nan,
        at_goal_fraction=float(sim.frozen.mean()),
        min_robot_distance=min_pair_distance(res.positions),
        phi_mean=float(res.phi.mean()),
        fmm_s=res.timings["fmm"], tree_s=res.timings["tree"], fmn_s=res.timings["fmn"],
        step_s=res.timings["fmm"] + res.timings["tree"] + res.timings["fmn"],
        gabriel_s=nan, gabriel_edges=nan, gabriel_kept=nan, gabriel_jaccard=nan,
        gabriel_survival=nan,
    )
    if gab is not None:
        rec.update(gabriel_s=gab["s"], gabriel_edges=gab["edges"], gabriel_kept=gab["kept"],
                   gabriel_jaccard=gab["jaccard"], gabriel_survival=gab["survival"])
    return rec


def write_records_csv(path, records) -> Path:
    """The per-step metrics as CSV (columns :data:`RECORD_FIELDS`)."""
    import csv

    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(RECORD_FIELDS)
        for r in records:
            w.writerow([_fmt(r[f]) for f in RECORD_FIELDS])
    os.replace(tmp, path)
    return path


def _fmt(v):
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(v)
    return v


def read_records_csv(path) -> dict:
    """Columns of a metrics CSV as float arrays."""
    import csv

    with open(path) as fh:
        rows = list(csv.reader(fh))
    head, body = rows[0], rows[1:]
    return {h: np.array([float(r[i]) for r in body]) for i, h in enumerate(head)}

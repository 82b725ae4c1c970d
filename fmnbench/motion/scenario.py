"""The one scenario type: goals, obstacles, the arena and the robot distribution (Figure 1).

Sign convention (paper §2), written here and nowhere else: a charge ``q`` at ``x0`` contributes
``-q V(|x - x0|)`` with ``V(r) = (1/2pi) log r`` to the potential ``phi``; goals carry negative
charges (``phi -> -inf`` there: attractive), obstacles positive ones (repulsive), and robots
move along ``-grad phi``. The FMM (:func:`fmnbench.fmm`) returns the raw kernel sum
``sum_j q_j log|x - y_j|`` and its gradient; :func:`phi_from_sums` turns them into

    phi = -(1 / (2 pi)) potential,    grad phi = -(1 / (2 pi)) gradient.

A :class:`Scenario` comes from a TOML file (:func:`load_scenario`, default the shipped
``scenario.toml``) or from plain charges (:meth:`Scenario.from_charges`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.config import CONFIG_DIR, Field, at_least, in_unit, positive
from ..core.seeds import rng
from ..core.validate import as_charges, as_points

DEFAULT_SCENARIO = CONFIG_DIR / "scenario.toml"
#: phi per unit of the FMM's kernel sum (the paper's sign and 1/(2 pi)).
PHI_PER_SUM = -1.0 / (2.0 * math.pi)

#: Scenario names the CLI accepts for ``--scenario`` (else a path to a TOML file).
NAMED = {"toy": "scenario.toml", "dense": "scenario_dense.toml"}
#: ``--scenario`` names that are a reading of a named scenario, not a file of their own, with the
#: config keys they set: ``uniform`` is the toy scenario with its charges left out of the
#: quad-tree (the tree of the robots alone; the claims' variants table's ``uniform`` cell).
READINGS = {"uniform": ("toy", {"ambient_in_tree": False})}
#: The figures whose configs have those keys (they build their own tree).
READING_FIGURES = ("fig1", "fig2", "fig3", "fig4", "fig5", "fig6")

SCHEMA = {
    "base": Field("str", "", help="a scenario TOML this one starts from (its keys, then ours)"),
    "name": Field("str", "scenario"),
    "obstacle_charges": Field("int", 0, at_least(0),
                              help="0: each obstacle's n; else this many charges in all, "
                                   "shared out in proportion to the obstacles' n"),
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


def phi_from_sums(potential, gradient=None):
    """``(phi, grad_phi)`` from the FMM's raw kernel sums (the paper's sign and 1/(2 pi));
    ``grad_phi`` is None when ``gradient`` is."""
    phi = PHI_PER_SUM * np.asarray(potential)
    return phi, (None if gradient is None else PHI_PER_SUM * np.asarray(gradient))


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


@dataclass(frozen=True)
class Scenario:
    """Ambient charges (goals ``q < 0``, obstacles ``q > 0``), the arena and the robots' law.

    ``charges_xy`` (M, 2) and ``charges_q`` (M,) are all ambient charges; ``is_goal`` (M,) marks
    the goals (robots stop there). ``bounds`` ``(lo, hi)`` is the arena ``[lo, hi]^2`` (None:
    unbounded). Robots are drawn ``top_fraction`` U(top half) + the rest U(bottom half).
    The arrays are validated and made read-only in the constructor.
    """

    charges_xy: np.ndarray
    charges_q: np.ndarray
    is_goal: np.ndarray
    bounds: tuple | None = None
    n_robots: int = 1000
    top_fraction: float = 0.8
    name: str = "scenario"
    config: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        xy = as_points(self.charges_xy, "charge positions")
        q = as_charges(self.charges_q, len(xy), "charges")
        goal = np.asarray(self.is_goal, dtype=bool).reshape(-1)
        if goal.shape != q.shape:
            raise ValueError(f"is_goal must have one entry per charge ({len(q)}); "
                             f"got {goal.shape}")
        if (q[goal] >= 0).any():
            raise ValueError("goals need negative charges")
        bounds = self.bounds
        if bounds is not None:
            lo, hi = (float(b) for b in bounds)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ValueError(f"bounds must be finite with lower < upper; got {bounds}")
            if ((xy < lo) | (xy > hi)).any():
                raise ValueError(f"charges must lie inside bounds [{lo}, {hi}]")
            bounds = (lo, hi)
        if not 0.0 <= self.top_fraction <= 1.0:
            raise ValueError(f"top_fraction must be in [0, 1]; got {self.top_fraction}")
        for name, a in (("charges_xy", xy), ("charges_q", q), ("is_goal", goal)):
            a = a.copy() if a is getattr(self, name) else a
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        object.__setattr__(self, "bounds", bounds)

    @classmethod
    def from_charges(cls, positions, charges, bounds=None, name="ambient") -> Scenario:
        """A plain charge set; the negative charges are the goals."""
        q = np.asarray(charges, dtype=np.float64).reshape(-1)
        return cls(positions, q, q < 0, bounds, name=name)

    @classmethod
    def from_goals_and_obstacles(cls, goals_xy, goals_q, obstacles_xy, obstacles_q,
                                 bounds=(-1.0, 1.0), **kw) -> Scenario:
        """Goals first, then obstacles (the charge order of a scenario file)."""
        gxy = np.asarray(goals_xy, dtype=np.float64).reshape(-1, 2)
        oxy = np.asarray(obstacles_xy, dtype=np.float64).reshape(-1, 2)
        q = np.concatenate([np.asarray(goals_q, np.float64).reshape(-1),
                            np.asarray(obstacles_q, np.float64).reshape(-1)])
        goal = np.arange(len(q)) < len(gxy)
        return cls(np.concatenate([gxy, oxy]), q, goal, bounds, **kw)

    # ---- views ---------------------------------------------------------------------------
    @property
    def goals_xy(self) -> np.ndarray:
        return self.charges_xy[self.is_goal]

    @property
    def goals_q(self) -> np.ndarray:
        return self.charges_q[self.is_goal]

    @property
    def obstacles_xy(self) -> np.ndarray:
        return self.charges_xy[~self.is_goal]

    @property
    def obstacles_q(self) -> np.ndarray:
        return self.charges_q[~self.is_goal]

    @property
    def charge_kind(self) -> np.ndarray:
        """(M,) 0 for a goal, 1 for an obstacle."""
        return np.where(self.is_goal, 0, 1)

    def charges(self):
        """All ambient charges: ``(positions (M, 2), q (M,))`` as writable float64 copies."""
        return (np.ascontiguousarray(self.charges_xy, dtype=np.float64).copy(),
                np.ascontiguousarray(self.charges_q, dtype=np.float64).copy())

    # ---- robots --------------------------------------------------------------------------
    def sample_robots(self, n: int | None = None, rng: np.random.Generator | None = None):
        """``n`` robots from ``top_fraction U(top half) + (1 - top_fraction) U(bottom half)``:
        each robot picks its half with a Bernoulli draw, then a uniform point in it."""
        n = self.n_robots if n is None else int(n)
        if n < 0:
            raise ValueError(f"n must be >= 0; got {n}")
        if self.bounds is None:
            raise ValueError("sampling robots needs a scenario with bounds")
        rng = np.random.default_rng() if rng is None else rng
        lo, hi = self.bounds
        mid = (lo + hi) / 2
        top = rng.random(n) < self.top_fraction
        x = rng.uniform(lo, hi, n)
        u = rng.random(n)
        y = np.where(top, mid + u * (hi - mid), lo + u * (mid - lo))
        return np.column_stack([x, y])

    def outside(self, points) -> np.ndarray:
        """(N,) bool: rows of ``points`` outside the arena (all False without bounds)."""
        pts = np.asarray(points)
        if self.bounds is None:
            return np.zeros(len(pts), dtype=bool)
        lo, hi = self.bounds
        return ((pts < lo) | (pts > hi)).any(axis=1)

    # ---- the potential -------------------------------------------------------------------
    def potential_and_gradient(self, points, eps: float = 0.5e-6, leaf_size=None):
        """``(phi, grad_phi, fmm_result)`` at ``points`` from the ambient charges, via the FMM
        (sources = charges, targets = points; ``fmm_result.tree`` is the tree of the points with
        the charges as extra points, ready for :func:`fmnbench.fmn`)."""
        from ..multipole.driver import fmm
        from ..tree.build import leaf_size_for_eps

        # The FMN's leaf size (FMMLIB2D's table), not the FMM's own, so the tree serves both.
        res = fmm(self.charges_xy, self.charges_q, targets=as_points(points, "points"), eps=eps,
                  grad=True, leaf_size=leaf_size or leaf_size_for_eps(eps), return_tree=True,
                  return_timings=True)
        phi, grad = phi_from_sums(res.potential, res.gradient)
        return phi, grad, res

    def phi(self, points, eps: float = 0.5e-6) -> np.ndarray:
        """``phi`` of the ambient charges at ``points`` (FMM, no gradient)."""
        from ..multipole.driver import fmm

        res = fmm(self.charges_xy, self.charges_q, targets=as_points(points, "points"), eps=eps,
                  grad=False)
        return phi_from_sums(res.potential)[0]

    def potential_direct(self, points):
        """``(phi, grad_phi)`` by direct summation (the exact oracle)."""
        from ..multipole.driver import direct

        pot, grad = direct(self.charges_xy, self.charges_q,
                           targets=as_points(points, "points"), grad=True)
        return phi_from_sums(pot, grad)


def scenario_path(name_or_path) -> Path:
    """The TOML of a named scenario (:data:`NAMED`: ``toy``, ``dense``) or the path given. A
    name of :data:`READINGS` is refused here (it is not a file): see :func:`scenario_choice`."""
    from ..core.config import resolve

    if str(name_or_path) in NAMED:
        return CONFIG_DIR / NAMED[str(name_or_path)]
    if str(name_or_path) in READINGS:
        raise ValueError(f"scenario {str(name_or_path)!r} (the {READINGS[str(name_or_path)][0]} "
                         "scenario with its charges left out of the quad-tree) applies to "
                         f"{', '.join(READING_FIGURES)} only: the others put the charges in the "
                         "tree of their motion")
    path = resolve(name_or_path)
    if not path.is_file():
        raise ValueError(f"scenario {str(name_or_path)!r} is neither one of "
                         f"{', '.join((*NAMED, *READINGS))} nor an existing TOML file")
    return path


def scenario_choice(name_or_path) -> tuple[Path, dict]:
    """A ``--scenario`` of the figures that build their own tree: its TOML and the config keys
    it sets (``{}`` except for :data:`READINGS`)."""
    name = str(name_or_path)
    if name in READINGS:
        base, keys = READINGS[name]
        return scenario_path(base), dict(keys)
    return scenario_path(name_or_path), {}


def _read_with_base(path: Path, seen=()) -> dict:
    """The TOML of ``path`` over the TOML of its ``base`` (top-level keys replace the base's)."""
    from ..core.config import read_toml, resolve

    data = read_toml(path)
    base = data.get("base")
    if not base:
        return data
    if not isinstance(base, str):
        raise ValueError(f"{path}: key 'base': expected a file name; got {base!r}")
    base_path = resolve(base, path)
    if base_path.resolve() in seen or base_path.resolve() == path.resolve():
        raise ValueError(f"{path}: key 'base': {base!r} includes itself")
    merged = _read_with_base(base_path, (*seen, path.resolve()))
    merged.update({k: v for k, v in data.items() if k != "base"})
    return merged


def _obstacle_counts(obstacles: list, total: int) -> list[int]:
    """Each obstacle's number of charges: its ``n``, or ``total`` shared in proportion."""
    ns = [ob["n"] for ob in obstacles]
    if total == 0 or not ns:
        return ns
    share = np.asarray(ns, dtype=float) / sum(ns) * total
    return [max(1, int(round(x))) for x in share]


def load_scenario(path=None) -> Scenario:
    """Read a scenario TOML (default the shipped ``scenario.toml``; ``base`` files first)."""
    from ..core.config import validate

    path = Path(path) if path is not None else DEFAULT_SCENARIO
    cfg = validate(_read_with_base(path), SCHEMA, str(path))
    lo, hi = cfg["bounds"]
    if not lo < hi:
        raise ValueError(f"{path}: key 'bounds': need lower < upper; got {cfg['bounds']}")
    if not cfg["goals"]:
        raise ValueError(f"{path}: key 'goals': at least one goal is needed")
    gxy = np.array([g["xy"] for g in cfg["goals"]], dtype=np.float64).reshape(-1, 2)
    gq = np.array([g["q"] for g in cfg["goals"]], dtype=np.float64)
    oxy, oq = [], []
    for ob, n in zip(cfg["obstacles"], _obstacle_counts(cfg["obstacles"],
                                                         cfg["obstacle_charges"]), strict=True):
        pts = _obstacle_points(dict(ob, n=n))
        oxy.append(pts)
        oq.append(np.full(len(pts), ob["q_total"] / len(pts)))
    oxy = np.concatenate(oxy) if oxy else np.zeros((0, 2))
    oq = np.concatenate(oq) if oq else np.zeros(0)
    allxy = np.concatenate([gxy, oxy])
    if ((allxy < lo) | (allxy > hi)).any():
        raise ValueError(f"{path}: charges must lie inside bounds {cfg['bounds']}")
    return Scenario.from_goals_and_obstacles(
        gxy, gq, oxy, oq, (lo, hi), n_robots=cfg["robots"]["n"],
        top_fraction=cfg["robots"]["top_fraction"], name=cfg["name"], config=cfg)


def scenario_robots(scenario: Scenario, seed: int, n: int | None = None) -> np.ndarray:
    """The scenario's robots for root ``seed`` (the ``scenario_robots`` stream)."""
    return scenario.sample_robots(n, rng(seed, "scenario_robots"))

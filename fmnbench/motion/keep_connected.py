"""Connectivity-keeping navigation: forces that keep the robots' UDG(R) connected (the paper's
Remarks, after Zavlanos & Pappas 2007).

Methods (``method``):

* ``none``: the plain motion.
* ``tether`` (ours, harmonic): every protected link ``(i, j)`` of length ``d`` puts one 2-D log
  charge at its midpoint ``m``, of FMM strength ``c = -pi k q(d)`` with Ji & Egerstedt's tension
  written as a charge, ``q(d) = d^2 (2R - d) / (R - d)^2``. The charges are extra *sources of the
  same FMM* that moves the robots (one pass; the tree is shaped by them too, so the FMN of a
  tethered run is built on a slightly finer tree). On the link's own endpoints, at distance
  ``d / 2`` from ``m``, the charge gives exactly Ji & Egerstedt's force
  ``-k (2R - d) / (R - d)^2 (x_i - x_j)``; on every *other* robot it is a harmonic attraction
  ``k q(d) / (2 r)`` toward the midpoint, at distance ``r``: stretched links draw the swarm
  toward themselves, i.e. toward staying together. The field stays a sum of log kernels.
* ``ji-egerstedt``: their non-harmonic law ``V = k d^2 / (R - d)`` on the same links, as pair
  forces ``-k (2R - d) / (R - d)^2 (x_i - x_j)`` summed over the links (O(links), no charges).
* ``lambda2``: gradient ascent of the algebraic connectivity (Sabattini, Chopra & Secchi 2013
  style): ``u_i = -k csch^2(lambda_2 - eps) sum_j (a_ij / sigma^2) (v_i - v_j)^2 (x_i - x_j)``
  over the UDG(R) links, ``a_ij`` and ``sigma`` of :mod:`fmnbench.motion.connectivity`, ``v`` the
  Fiedler vector. *Centralised*: lambda_2 and v come from one eigensolve over all robots
  (LOBPCG, warm-started from the previous step's v). Links may break while the graph holds;
  nothing guards the step.

Protected links (``tether`` and ``ji-egerstedt``; ``links``):

* at the first step, the minimum spanning forest (MSF) of UDG(R) (the Euclidean MST's links of
  length ``<= R``): the sparsest structure with UDG(R)'s components, and the one whose links are
  shortest (an MST link near R exists only where no shorter alternative does), so the tension
  acts only where the network is thin;
* afterwards, every ``refresh`` steps, the MSF of the candidates: last step's protected links
  still ``<= R`` (a link stays protected until released past R), plus the new links of length
  ``<= R - margin R`` (hysteresis: a link enters only well inside range, so its charge starts
  bounded) from the Delaunay graph (``msf``: then it is the exact MSF of that candidate graph,
  since a Euclidean MSF lies in the Delaunay graph) or from the step's FMN (``rfmn``: no extra
  graph to build). Links the MSF no longer needs are released, so the swarm is free to move
  where the network is thick.

Discrete-time guard: after the dynamics propose ``x_{k+1}``, a robot with a protected link longer
than ``R_guard = R - margin R / 2`` has its step scaled back (halved, up to 8 times, then
cancelled) together with the link's other end, until no protected link exceeds ``R_guard``.
Since every protected link is within ``R_guard`` at ``x_k`` and a cancelled step leaves it
there, this ends, and no step can carry a protected link past R whatever ``dt``. Because the
next step's protected links contain a spanning forest of this step's (the candidates include
them), UDG(R)'s number of components can only fall: a swarm connected at step 0 stays connected.
A robot held back loses the same fraction of its velocity; one that reached a goal during a
step it then had cancelled is not counted as arrived.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..core.config import Field, positive
from .connectivity import (
    check_range,
    components,
    edge_weights,
    fiedler,
    laplacian,
    pair_lengths,
    sigma_squared,
    udg_pairs,
)

METHODS = ("none", "tether", "ji-egerstedt", "lambda2")
LINKS = ("msf", "rfmn")
#: Guard: halvings of a violating robot's step before it is cancelled.
GUARD_HALVINGS = 8


def _margin(x):
    return None if 0 < x < 1 else f"must be in (0, 1); got {x}"


#: Config keys of connectivity keeping (``range`` 0: no radio range, nothing measured).
KEEP_SCHEMA = {
    "range": Field("float", 0.0, lambda x: None if x >= 0 else f"must be >= 0; got {x}",
                   help="radio range R (0: off)"),
    "keep_connected": Field("str", "none", choices=METHODS),
    "keep_gain": Field("float", 0.05, positive, help="k of the tension / lambda_2 law"),
    "keep_margin": Field("float", 0.1, _margin, help="hysteresis margin, a fraction of R"),
    "keep_links": Field("str", "msf", choices=LINKS),
    "keep_refresh": Field("int", 1, lambda x: None if x >= 1 else f"must be >= 1; got {x}"),
    "lambda2_eps": Field("float", 0.01, positive, help="eps in csch^2(lambda_2 - eps)"),
}


def tension_charge(d, r: float):
    """Ji & Egerstedt's tension as a log charge: ``q(d) = d^2 (2R - d) / (R - d)^2`` (inf at
    ``d >= R``)."""
    d = np.asarray(d, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(d < r, d * d * (2 * r - d) / np.square(r - d), np.inf)


def tension_pair_forces(points, links, r: float, gain: float) -> np.ndarray:
    """Ji & Egerstedt's force on every robot, summed over ``links``:
    ``F_i = -k sum_j (2R - d) / (R - d)^2 (x_i - x_j)`` (the gradient of ``k d^2 / (R - d)``)."""
    f = np.zeros_like(points)
    if len(links) == 0:
        return f
    i, j = links[:, 0], links[:, 1]
    dx = points[i] - points[j]
    d = _strength_lengths(points, links, r)
    c = -gain * (2 * r - d) / np.square(r - d)
    pf = c[:, None] * dx
    for a in range(2):
        f[:, a] += np.bincount(i, pf[:, a], len(points)) - np.bincount(j, pf[:, a], len(points))
    return f


def midpoint_charges(points, links, r: float, gain: float):
    """The tether's FMM sources: link midpoints and strengths ``-pi k q(d)`` (module doc)."""
    i, j = links[:, 0], links[:, 1]
    mid = 0.5 * (points[i] + points[j])
    q = -math.pi * gain * tension_charge(_strength_lengths(points, links, r), r)
    return mid, q


def lambda2_forces(points, r: float, gain: float, eps: float, v0=None, state=None):
    """The lambda_2 gradient law (module docstring) and ``(lambda_2, v)`` it used (``v0``,
    ``state``: :func:`fmnbench.motion.connectivity.fiedler`'s warm start)."""
    n = len(points)
    f = np.zeros_like(points)
    pairs = udg_pairs(points, r)
    k, lab = components(n, pairs)
    if k > 1:
        # Disconnected (lambda_2 = 0): the law keeps what is left, the largest component.
        big = lab == np.argmax(np.bincount(lab))
        idx = np.flatnonzero(big)
        f[idx] = lambda2_forces(points[idx], r, gain, eps, None)[0]
        return f, 0.0, None
    d = pair_lengths(points, pairs)
    a = edge_weights(d, r)
    lam2, v = fiedler(laplacian(n, pairs, a), v0, state=state)
    if lam2 <= 0 or len(pairs) == 0:
        return f, lam2, v
    x = max(lam2 - eps, 1e-3 * eps)  # below eps the barrier is at its (finite) cap
    csch2 = 1.0 / math.sinh(x) ** 2
    i, j = pairs[:, 0], pairs[:, 1]
    w = -gain * csch2 * (a / sigma_squared(r)) * np.square(v[i] - v[j])
    pf = w[:, None] * (points[i] - points[j])
    for k in range(2):
        f[:, k] += np.bincount(i, pf[:, k], n) - np.bincount(j, pf[:, k], n)
    return f, lam2, v


def msf_links(n: int, candidates, lengths) -> np.ndarray:
    """Minimum spanning forest of the candidate links (weights: length ranks, so that no length
    is taken for scipy's implicit zero), (F, 2) int64 with i < j."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import minimum_spanning_tree

    if len(candidates) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    order = np.argsort(lengths, kind="stable")
    w = np.empty(len(candidates))
    w[order] = np.arange(1, len(candidates) + 1, dtype=np.float64)
    t = minimum_spanning_tree(sp.coo_matrix((w, (candidates[:, 0], candidates[:, 1])),
                                            shape=(n, n)).tocsr()).tocoo()
    out = np.sort(np.stack([t.row, t.col], axis=1).astype(np.int64), axis=1)
    return out[np.lexsort((out[:, 1], out[:, 0]))]


def _sq_lengths(points, links) -> np.ndarray:
    dx = points[links[:, 0]] - points[links[:, 1]]
    return np.einsum("ij,ij->i", dx, dx)


def _strength_lengths(points, links, r: float) -> np.ndarray:
    """Link lengths for the tension's strength, capped at ``R (1 - 1e-3)`` so that a link at
    exactly R (possible only at the first step) has a finite strength."""
    return np.minimum(pair_lengths(points, links), r * (1.0 - 1e-3))


def _unique_links(links, n: int) -> np.ndarray:
    """Distinct links with i < j, sorted (one int64 key per link: far cheaper than a row sort)."""
    s = np.sort(np.asarray(links, dtype=np.int64).reshape(-1, 2), axis=1)
    key = np.unique(s[:, 0] * n + s[:, 1])
    return np.stack([key // n, key % n], axis=1)


@dataclass(frozen=True)
class KeepParams:
    """Connectivity keeping (module docstring); ``range`` R > 0 is required for any method."""

    method: str = "none"
    range: float = 0.2
    gain: float = 0.05
    margin: float = 0.1
    links: str = "msf"
    refresh: int = 1
    lambda2_eps: float = 0.01

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(f"keep_connected must be one of {', '.join(METHODS)}; "
                             f"got {self.method!r}")
        if self.links not in LINKS:
            raise ValueError(f"keep_links must be one of {', '.join(LINKS)}; got {self.links!r}")
        object.__setattr__(self, "range", check_range(self.range))
        for name in ("gain", "lambda2_eps"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"keep {name} must be a finite number > 0; got {v!r}")
        if not 0 < self.margin < 1:
            raise ValueError(f"keep_margin must be in (0, 1); got {self.margin}")
        if int(self.refresh) != self.refresh or self.refresh < 1:
            raise ValueError(f"keep_refresh must be an integer >= 1; got {self.refresh!r}")

    @classmethod
    def from_config(cls, cfg: dict) -> KeepParams:
        return cls(method=cfg["keep_connected"], range=cfg["range"], gain=cfg["keep_gain"],
                   margin=cfg["keep_margin"], links=cfg["keep_links"],
                   refresh=cfg["keep_refresh"], lambda2_eps=cfg["lambda2_eps"])

    @property
    def guard_range(self) -> float:
        return self.range * (1.0 - 0.5 * self.margin)

    @property
    def entry_range(self) -> float:
        return self.range * (1.0 - self.margin)


class Keeper:
    """One run's connectivity keeping: the protected links, their charges or forces, the guard.

    Per step: :meth:`prepare` (before the FMM: links refreshed, the tether's charges handed to
    the simulation), :meth:`extra_force` (after it: the pair or lambda_2 forces), :meth:`guard`
    (after the dynamics' step). ``seconds`` accumulates the time spent in all three.
    """

    def __init__(self, params: KeepParams):
        self.p = params
        self.links = None  # protected links (F, 2) or None before the first step
        self.fiedler = None  # last lambda_2 method's Fiedler vector (warm start)
        self.lambda2 = float("nan")
        self.solver = {}  # the Fiedler solver's kept factorisation (warm start)
        self.seconds = 0.0
        self.guard_hits = 0  # robots whose step the guard scaled back, summed over steps
        self._step = 0

    @property
    def protects(self) -> bool:
        return self.p.method in ("tether", "ji-egerstedt")

    def prepare(self, sim, fmn_graph=None) -> None:
        """Refresh the protected links at ``sim.x`` and set the tether's FMM charges."""
        if not self.protects:
            return
        t0 = time.perf_counter()
        x = sim.x
        if self.links is None:
            self.links = self._initial_links(x)
        elif self._step % self.p.refresh == 0:
            self.links = self._refreshed_links(x, fmn_graph)
        self._step += 1
        if self.p.method == "tether":
            sim.extra_charges = midpoint_charges(x, self.links, self.p.range, self.p.gain)
        self.seconds += time.perf_counter() - t0

    def _initial_links(self, x) -> np.ndarray:
        from ..graphs.proximity import emst_edges

        e = emst_edges(x)
        return e[pair_lengths(x, e) <= self.p.range] if len(e) else e

    def _refreshed_links(self, x, fmn_graph) -> np.ndarray:
        if self.p.links == "msf":
            from ..graphs.proximity import delaunay_edges

            new = delaunay_edges(x)
        else:
            new = (fmn_graph.edges if fmn_graph is not None
                   else np.zeros((0, 2), dtype=np.int64))
        new = new[pair_lengths(x, new) <= self.p.entry_range] if len(new) else new
        old = self.links[pair_lengths(x, self.links) <= self.p.range] if len(self.links) else \
            self.links
        cand = _unique_links(np.concatenate([old, new.astype(np.int64)]), len(x))
        return msf_links(len(x), cand, pair_lengths(x, cand))

    def extra_force(self, x) -> np.ndarray | None:
        """Forces added to the FMM's (``ji-egerstedt``, ``lambda2``); None for the others."""
        m = self.p.method
        if m not in ("ji-egerstedt", "lambda2"):
            return None
        t0 = time.perf_counter()
        if m == "ji-egerstedt":
            f = tension_pair_forces(x, self.links, self.p.range, self.p.gain)
        else:
            f, self.lambda2, self.fiedler = lambda2_forces(x, self.p.range, self.p.gain,
                                                          self.p.lambda2_eps, self.fiedler,
                                                          self.solver)
        self.seconds += time.perf_counter() - t0
        return f

    def guard(self, sim, x_old, frozen_old) -> int:
        """Scale back the step just taken (``x_old`` -> ``sim.x``) until no protected link is
        longer than the guard range; returns the number of robots held back."""
        if not self.protects or self.links is None or len(self.links) == 0:
            return 0
        t0 = time.perf_counter()
        x_new = sim.x
        i, j = self.links[:, 0], self.links[:, 1]
        alpha = np.ones(len(x_new))
        # a link already past the guard range (possible only at the first step) may not grow
        lim2 = np.maximum(self.p.guard_range ** 2, _sq_lengths(x_old, self.links))
        step = x_new - x_old
        for it in range(GUARD_HALVINGS + len(x_new) + 1):
            pos = x_old + alpha[:, None] * step
            bad = _sq_lengths(pos, self.links) > lim2
            if not bad.any():
                break
            ends = np.unique(np.concatenate([i[bad], j[bad]]))
            if it < GUARD_HALVINGS:
                alpha[ends] *= 0.5
            else:
                # cancel the step of a violating robot still moving (of both ends once)
                moving = ends[alpha[ends] > 0]
                alpha[moving if len(moving) else ends] = 0.0
        held = alpha < 1.0
        n_held = int(held.sum())
        if n_held:
            sim.x = x_old + alpha[:, None] * step
            sim.v = sim.v * alpha[:, None]
            # a robot that reached a goal only on the cancelled part of its step has not
            sim.frozen = np.where(held & ~frozen_old, False, sim.frozen)
            self.guard_hits += n_held
        self.seconds += time.perf_counter() - t0
        return n_held

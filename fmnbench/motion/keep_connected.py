"""Connectivity-keeping navigation: forces that keep the robots' UDG(R) connected (the paper's
Remarks, after Zavlanos & Pappas 2007).

Methods (``method``):

* ``none``: the plain motion.
* ``tether`` (ours, harmonic): every protected link ``(i, j)`` of length ``d`` is one 2-D log
  charge at its midpoint ``m``, of FMM strength ``c = -pi k q(d)`` with Ji & Egerstedt's tension
  written as a charge, ``q(d) = d^2 (2R - d) / (R - d)^2``. On the link's own endpoints, at
  distance ``d / 2`` from ``m``, the charge gives exactly Ji & Egerstedt's force
  ``-k (2R - d) / (R - d)^2 (x_i - x_j)``; on every *other* robot it is a harmonic attraction
  ``k q(d) / (2 r)`` toward the midpoint, at distance ``r``: stretched links draw the swarm
  toward themselves, i.e. toward staying together. The field stays a sum of log kernels.
  Which robots feel a charge depends on the link (``taut``): a *taut* link (``d > taut R``,
  default R / 2) puts its charge among the sources of the *same FMM* that moves the robots
  (one pass; the tree is shaped by them too), so every robot feels it; a *relaxed* link
  (``d <= taut R``) is a pair-addressed near-field term, the charge's exact force on its two
  endpoints only (O(links)). A relaxed link's charge is ``q <= 1.5 taut^2 R`` against ``89 R``
  at ``0.9 R``: its pull on the others is negligible, while charging all ~N links would
  give the FMM ~N extra sources (2.7x the plain step at 1e5 robots, where the plain FMM has
  only the scenario's charges). ``taut = 0``: every link through the FMM.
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
* afterwards, every ``refresh`` steps, incrementally (:mod:`fmnbench.motion.protected_links`):
  last step's relaxed links are kept; its taut links still ``<= R`` (a link stays protected
  until released past R) are re-chosen, by Kruskal over the trees of the relaxed links, among
  themselves and the new links of length ``<= R - margin R`` (hysteresis: a link enters only
  well inside range, so its charge starts bounded) that join two trees. New links come from
  the last step's FMN (``rfmn``, the default: no extra graph, its links come from the FMM's own
  tree and leaf lists) or from the Delaunay graph (``msf``: with ``taut = 0`` the exact MSF of
  last step's links and UDG(R) within the entry range, since a Euclidean MSF lies in the
  Delaunay graph). A taut link is released when a shorter one closes its cut, so the swarm is
  free to move where the network is thick.

Discrete-time guard: after the dynamics propose ``x_{k+1}``, a robot with a protected link longer
than ``R_guard = R - margin R / 2`` has its step scaled back (halved, up to 8 times, then
cancelled) together with the link's other end, until no protected link exceeds ``R_guard``.
Since every protected link is within ``R_guard`` at ``x_k`` and a cancelled step leaves it
there, this ends, and no step can carry a protected link past R whatever ``dt``. Because the
next step's protected links contain a spanning forest of this step's (relaxed links kept, taut
ones in the Kruskal pool), UDG(R)'s number of components can only fall: a swarm connected at
step 0 stays connected.
A robot held back loses the same fraction of its velocity; one that reached a goal during a
step it then had cancelled is not counted as arrived.

Not offered: protecting only UDG(R)'s critical links (bridges). It needs all of UDG(R) each
step (4.7e6 pairs at 1e5 robots, R = 0.03: the pair query alone is 3x the plain step's CPU)
and guarantees nothing: where UDG(R) is 2-edge-connected (fig8's split scenario at its start:
no bridge) two links of one cut may break in the same step with no link protected. The taut /
relaxed split already makes protecting the whole forest cheap.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..core.config import Field, positive
from .connectivity import check_range, pair_lengths, pair_offsets, sigma_squared, udg_spectrum
from .protected_links import msf_links, refresh_forest  # noqa: F401 (msf_links: re-exported)

METHODS = ("none", "tether", "ji-egerstedt", "lambda2")
LINKS = ("rfmn", "msf")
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
    "keep_links": Field("str", "rfmn", choices=LINKS),
    "keep_refresh": Field("int", 1, lambda x: None if x >= 1 else f"must be >= 1; got {x}"),
    "keep_taut": Field("float", 0.5, lambda x: None if 0 <= x < 1 else
                       f"must be in [0, 1); got {x}",
                       help="links longer than this fraction of R are re-chosen each step and "
                            "charged through the FMM"),
    "lambda2_eps": Field("float", 0.01, positive, help="eps in csch^2(lambda_2 - eps)"),
}


def tension_charge(d, r: float):
    """Ji & Egerstedt's tension as a log charge: ``q(d) = d^2 (2R - d) / (R - d)^2`` (inf at
    ``d >= R``)."""
    d = np.asarray(d, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(d < r, d * d * (2 * r - d) / np.square(r - d), np.inf)


def tension_pair_forces(points, links, r: float, gain: float, lengths=None) -> np.ndarray:
    """Ji & Egerstedt's force on every robot, summed over ``links``:
    ``F_i = -k sum_j (2R - d) / (R - d)^2 (x_i - x_j)`` (the gradient of ``k d^2 / (R - d)``);
    ``lengths``: the links' lengths at ``points`` when already known."""
    f = np.zeros_like(points)
    if len(links) == 0:
        return f
    i, j = links[:, 0], links[:, 1]
    dz = pair_offsets(points, links)
    d = _strength_lengths(points, links, r, lengths)
    c = -gain * (2 * r - d) / np.square(r - d)
    n = len(points)
    for a, part in enumerate((c * dz.real, c * dz.imag)):
        f[:, a] += np.bincount(i, part, n) - np.bincount(j, part, n)
    return f


def midpoint_charges(points, links, r: float, gain: float, lengths=None):
    """The tether's FMM sources: link midpoints and strengths ``-pi k q(d)`` (module doc)."""
    i, j = links[:, 0], links[:, 1]
    mid = 0.5 * (points[i] + points[j])
    q = -math.pi * gain * tension_charge(_strength_lengths(points, links, r, lengths), r)
    return mid, q


def lambda2_forces(points, r: float, gain: float, eps: float, v0=None, state=None,
                   spectrum=None):
    """The lambda_2 gradient law (module docstring) and ``(lambda_2, v)`` it used (``v0``,
    ``state``: :func:`fmnbench.motion.connectivity.fiedler`'s warm start; ``spectrum``: a
    :class:`~fmnbench.motion.connectivity.UdgSpectrum` at ``points``, computed if None)."""
    n = len(points)
    f = np.zeros_like(points)
    s = udg_spectrum(points, r, v0, state) if spectrum is None else spectrum
    if s.n_components > 1:
        # Disconnected (lambda_2 = 0): the law keeps what is left, the largest component.
        lab = s.labels
        idx = np.flatnonzero(lab == np.argmax(np.bincount(lab)))
        f[idx] = lambda2_forces(points[idx], r, gain, eps, None)[0]
        return f, 0.0, None
    lam2, v, pairs = s.lambda2, s.fiedler, s.pairs
    if lam2 <= 0 or len(pairs) == 0:
        return f, lam2, v
    x = max(lam2 - eps, 1e-3 * eps)  # below eps the barrier is at its (finite) cap
    csch2 = 1.0 / math.sinh(x) ** 2
    i, j = pairs[:, 0], pairs[:, 1]
    w = -gain * csch2 * (s.weights / sigma_squared(r)) * np.square(v[i] - v[j])
    pf = w[:, None] * (points[i] - points[j])
    for k in range(2):
        f[:, k] += np.bincount(i, pf[:, k], n) - np.bincount(j, pf[:, k], n)
    return f, lam2, v


def _sq_lengths(points, links) -> np.ndarray:
    dz = pair_offsets(points, links)
    return dz.real * dz.real + dz.imag * dz.imag


def _strength_lengths(points, links, r: float, lengths=None) -> np.ndarray:
    """Link lengths for the tension's strength, capped at ``R (1 - 1e-3)`` so that a link at
    exactly R (possible only at the first step) has a finite strength."""
    d = pair_lengths(points, links) if lengths is None else lengths
    return np.minimum(d, r * (1.0 - 1e-3))


@dataclass(frozen=True)
class KeepParams:
    """Connectivity keeping (module docstring); ``range`` R > 0 is required for any method."""

    method: str = "none"
    range: float = 0.2
    gain: float = 0.05
    margin: float = 0.1
    links: str = "rfmn"
    refresh: int = 1
    lambda2_eps: float = 0.01
    taut: float = 0.5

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
        if not (isinstance(self.taut, (int, float)) and 0 <= self.taut < 1):
            raise ValueError(f"keep_taut must be in [0, 1); got {self.taut!r}")
        if int(self.refresh) != self.refresh or self.refresh < 1:
            raise ValueError(f"keep_refresh must be an integer >= 1; got {self.refresh!r}")

    @classmethod
    def from_config(cls, cfg: dict) -> KeepParams:
        return cls(method=cfg["keep_connected"], range=cfg["range"], gain=cfg["keep_gain"],
                   margin=cfg["keep_margin"], links=cfg["keep_links"],
                   refresh=cfg["keep_refresh"], lambda2_eps=cfg["lambda2_eps"],
                   taut=cfg["keep_taut"])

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
        # UDG(R) and its spectrum at the positions of the last lambda_2 force, for the record
        self.spectrum = self.spectrum_at = None
        self.seconds = 0.0
        self.guard_hits = 0  # robots whose step the guard scaled back, summed over steps
        self._step = 0
        self._at = self._d = None  # positions of the last prepare and the links' lengths there
        self._relaxed = None  # the tether's pair-addressed links and their lengths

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
            self.links, d = self._initial_links(x)
        elif self._step % self.p.refresh == 0:
            self.links, d = self._refreshed_links(x, fmn_graph)
        else:
            d = pair_lengths(x, self.links)
        self._step += 1
        # the links' lengths at x, reused by the forces and the guard while x is the same array
        self._at, self._d = x, d
        if self.p.method == "tether":
            # taut links through the FMM (felt by every robot), relaxed ones on their own ends
            taut = d > self.p.taut * self.p.range
            relaxed, taut = np.flatnonzero(~taut), np.flatnonzero(taut)
            self._relaxed = (np.take(self.links, relaxed, axis=0), d[relaxed])
            sim.extra_charges = midpoint_charges(x, np.take(self.links, taut, axis=0),
                                                 self.p.range, self.p.gain, d[taut])
        self.seconds += time.perf_counter() - t0

    def _initial_links(self, x) -> tuple[np.ndarray, np.ndarray]:
        from ..graphs.proximity import emst_edges

        e = emst_edges(x)
        d = pair_lengths(x, e)
        keep = d <= self.p.range
        return e[keep], d[keep]

    def _refreshed_links(self, x, fmn_graph) -> tuple[np.ndarray, np.ndarray]:
        if self.p.links == "msf":
            from ..graphs.proximity import delaunay_edges

            new = delaunay_edges(x)
        else:
            new = (fmn_graph.edges if fmn_graph is not None
                   else np.zeros((0, 2), dtype=np.int64))
        return refresh_forest(x, self.links, new, self.p.range, self.p.entry_range, self.p.taut)

    def extra_force(self, x) -> np.ndarray | None:
        """Forces added to the FMM's (``ji-egerstedt``, ``lambda2``, the tether's relaxed
        links); None for ``none``."""
        m = self.p.method
        if m == "none":
            return None
        t0 = time.perf_counter()
        if m != "lambda2":
            # the tether's relaxed links: their charge's force on their own two ends, exactly
            links, d = (self.links, self._d) if m == "ji-egerstedt" else self._relaxed
            f = tension_pair_forces(x, links, self.p.range, self.p.gain,
                                    d if x is self._at else None)
        else:
            self.spectrum = udg_spectrum(x, self.p.range, self.fiedler, self.solver)
            self.spectrum_at = x
            f, self.lambda2, self.fiedler = lambda2_forces(x, self.p.range, self.p.gain,
                                                          self.p.lambda2_eps,
                                                          spectrum=self.spectrum)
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
        lim2 = np.full(len(self.links), self.p.guard_range ** 2)
        # (the lengths known at x_old single out the few links that may be past it)
        over = (np.flatnonzero(self._d > self.p.guard_range * (1 - 1e-9)) if x_old is self._at
                else np.arange(len(self.links)))
        lim2[over] = np.maximum(lim2[over], _sq_lengths(x_old, self.links[over]))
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

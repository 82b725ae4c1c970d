"""The range-limited network of robots in motion: UDG(R), its weighted Laplacian and lambda_2.

``UDG(R)`` joins every pair of robots at distance ``<= R`` (a radio of range R; the same graph as
:func:`fmnbench.graphs.proximity.rgg`, built here with a k-d tree pair query because it runs
every step). Its weighted Laplacian has weights

    a_ij = exp(-d_ij^2 / (2 sigma^2))  for d_ij <= R,   0 beyond,

with ``sigma`` set by a weight of :data:`EDGE_WEIGHT_AT_RANGE` (0.2) at ``d = R``:
``sigma^2 = R^2 / (2 ln 5)``. Its algebraic connectivity ``lambda_2`` (second smallest
eigenvalue; 0 exactly when UDG(R) is disconnected) and Fiedler vector come from
:func:`fiedler`: preconditioned inverse iteration (one-vector LOBPCG) on the sparse
Laplacian, deflated against the constant vector, warm-started from the previous step's
Fiedler vector and preconditioned by an earlier step's factorisation (the swarm changes little
per step), ARPACK shift-invert when cold, a dense ``eigh`` for small graphs. These are
*centralised* quantities: one process sees every robot.

:func:`range_measures` is what a motion run records per step: connected or not, number of
components, robots cut off from the largest component, lambda_2, and whether ``RFMN(R)`` (the
step's FMN restricted to links ``<= R``) is connected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Edge weight at d = R, which fixes sigma (sigma^2 = R^2 / (2 ln(1 / 0.2))).
EDGE_WEIGHT_AT_RANGE = 0.2
#: Up to this many robots lambda_2 is computed by a dense eigh (exact, and fast at that size).
DENSE_MAX = 300


def check_range(r) -> float:
    if isinstance(r, bool) or not isinstance(r, (int, float, np.integer, np.floating)):
        raise ValueError(f"range must be a number > 0; got {r!r}")
    r = float(r)
    if not (math.isfinite(r) and r > 0):
        raise ValueError(f"range must be a finite number > 0; got {r}")
    return r


def sigma_squared(r: float) -> float:
    """``sigma^2`` of the edge weights: ``exp(-R^2 / (2 sigma^2)) = 0.2``."""
    return r * r / (2.0 * math.log(1.0 / EDGE_WEIGHT_AT_RANGE))


def udg_pairs(points, r: float) -> np.ndarray:
    """All pairs ``i < j`` at distance ``<= r``, (E, 2) int64 (k-d tree pair query)."""
    from scipy.spatial import cKDTree

    pts = np.asarray(points, dtype=np.float64)
    if len(pts) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    return cKDTree(pts).query_pairs(r, output_type="ndarray").astype(np.int64)


def pair_offsets(points, pairs) -> np.ndarray:
    """``x_i - x_j`` for every pair as complex numbers (``dx + i dy``): a 1-D gather of the
    points viewed as complex, ~10x faster than gathering (N, 2) rows."""
    pts = np.ascontiguousarray(points, dtype=np.float64)
    z = pts.view(np.complex128).reshape(-1)
    return np.take(z, pairs[:, 0]) - np.take(z, pairs[:, 1])


def pair_lengths(points, pairs) -> np.ndarray:
    return np.abs(pair_offsets(points, pairs))


def edge_weights(lengths, r: float) -> np.ndarray:
    """``a_ij`` of the module docstring for links of the given lengths (0 beyond ``r``)."""
    d = np.asarray(lengths, dtype=np.float64)
    return np.where(d <= r, np.exp(-d * d / (2.0 * sigma_squared(r))), 0.0)


def laplacian(n: int, pairs, weights):
    """The weighted graph Laplacian ``D - A`` as a scipy CSR matrix (rows by a counting sort;
    column indices unsorted, no duplicates: ``pairs`` are distinct)."""
    import scipy.sparse as sp

    i = np.asarray(pairs[:, 0], dtype=np.int32)
    j = np.asarray(pairs[:, 1], dtype=np.int32)
    w = np.asarray(weights, dtype=np.float64)
    ar = np.arange(n, dtype=np.int32)
    deg = np.bincount(i, w, n) + np.bincount(j, w, n)
    rows, cols = np.concatenate([i, j, ar]), np.concatenate([j, i, ar])
    vals = np.concatenate([-w, -w, deg])
    try:
        from scipy.sparse._sparsetools import coo_tocsr
    except ImportError:  # pragma: no cover - a scipy without it: the public (sorting) build
        return sp.csr_matrix((vals, (rows, cols)), shape=(n, n))
    ptr = np.empty(n + 1, dtype=np.int32)
    ind = np.empty(len(rows), dtype=np.int32)
    dat = np.empty(len(rows))
    coo_tocsr(n, n, len(rows), rows, cols, vals, ptr, ind, dat)
    return sp.csr_matrix((dat, ind, ptr), shape=(n, n))


def components(n: int, pairs) -> tuple[int, np.ndarray]:
    """Number of connected components and each vertex's component label."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    a = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    k, lab = connected_components(a, directed=False)
    return int(k), lab


def fiedler(lap, v0=None, tol: float = 1e-6, max_iter: int = 25,
            state: dict | None = None) -> tuple[float, np.ndarray]:
    """``(lambda_2, v)``: the Laplacian's second smallest eigenvalue and a unit eigenvector
    orthogonal to the constant vector. ``v0``: a warm start (the previous Fiedler vector).

    Warm: preconditioned inverse iteration accelerated as one-vector LOBPCG (Rayleigh-Ritz over
    ``y``, ``M (L y - rho(y) y)`` and the last step), deflated against the constant vector,
    with ``M`` the sparse LU of ``L' + delta I`` (``delta`` = 1e-3
    of the largest degree) for the Laplacian ``L'`` of an earlier step kept in ``state``: the
    swarm changes little per step, so a stale factorisation is a good preconditioner and most
    steps need no new one. Refactorised when the stale one does not reach the residual ``tol``
    (times the largest degree) in 15 iterations. Cold, or not converged: ARPACK in shift-invert
    mode around ``-delta`` (``eigsh``, k = 2: the zero eigenvalue and lambda_2). Up to
    :data:`DENSE_MAX` vertices: a dense ``eigh``."""
    from ..core.blas import single_blas_thread

    n = lap.shape[0]
    if n < 2:
        return 0.0, np.zeros(n)
    # small dense algebra: spinning BLAS threads beside Taichi's cost 100x (core.blas)
    with single_blas_thread():
        return _fiedler(lap, n, v0, tol, max_iter, state)


def _fiedler(lap, n, v0, tol, max_iter, state):
    if n <= DENSE_MAX:
        return _dense_fiedler(lap)
    import scipy.sparse as sp

    scale = max(float(lap.diagonal().max()), 1e-300)
    delta = 1e-3 * scale
    state = {} if state is None else state
    if v0 is not None and len(v0) == n and np.isfinite(v0).all() and np.any(v0):
        from scipy.sparse.linalg import splu

        y0 = np.asarray(v0, dtype=np.float64) - np.mean(v0)
        y0 /= np.linalg.norm(y0)
        stale = state.get("n") == n and "lu" in state
        for fresh in ((False, True) if stale else (True,)):
            if fresh:
                state["lu"] = splu((lap + delta * sp.identity(n, format="csc")).tocsc(),
                                   permc_spec="MMD_AT_PLUS_A")
                state["n"] = n
                state["factorisations"] = state.get("factorisations", 0) + 1
            got = _lobpcg(lap, state["lu"], y0, tol * scale, max_iter if fresh else 15)
            if got is not None:
                return got
    from scipy.sparse.linalg import eigsh

    start = np.ones(n) if v0 is None or len(v0) != n else np.asarray(v0) + 1.0 / math.sqrt(n)
    w, vec = eigsh(lap.tocsc(), k=2, sigma=-delta, which="LM", v0=start, tol=tol)
    order = np.argsort(w)
    v = vec[:, order[1]]
    return max(float(w[order[1]]), 0.0), v / np.linalg.norm(v)


def _lobpcg(lap, lu, y, tol: float, iters: int):
    """One-vector LOBPCG, deflated against the constant vector: Rayleigh-Ritz over ``[y, w, p]``
    with ``w = M (L y - rho y)`` the preconditioned residual and ``p`` the last step (the
    PINVIT step with an optimal length and momentum: far fewer iterations with a stale ``M``).
    None when the residual does not reach ``tol`` in ``iters`` iterations."""
    y = y.copy()
    ly = lap @ y
    rho = float(y @ ly)
    p = None
    for _ in range(iters):
        res = ly - rho * y
        if np.linalg.norm(res) <= tol:
            return max(rho, 0.0), y
        w = lu.solve(res)
        cols = [y, w - w.mean()] + ([] if p is None else [p])
        q, rr = np.linalg.qr(np.column_stack(cols))
        keep = np.abs(np.diag(rr)) > 1e-10 * np.abs(rr[0, 0])
        q = q[:, keep]
        lq = lap @ q
        theta, c = np.linalg.eigh(q.T @ lq)
        c0 = c[:, 0]
        y_new = q @ c0
        p = y_new - y * float(y @ y_new)  # the step's direction off y
        y, ly = y_new, lq @ c0
        nrm = np.linalg.norm(y)
        y, ly = y / nrm, ly / nrm
        pn = np.linalg.norm(p)
        p = p / pn if pn > 0 else None
        rho = float(y @ ly)
    if np.linalg.norm(ly - rho * y) <= tol:
        return max(rho, 0.0), y
    return None


def _dense_fiedler(lap) -> tuple[float, np.ndarray]:
    w, vec = np.linalg.eigh(lap.toarray())
    return max(float(w[1]), 0.0), vec[:, 1]


@dataclass
class RangeMeasures:
    """The range-limited network of one configuration (module docstring)."""

    connected: bool
    n_components: int
    cut_off: int  # robots outside the largest component
    lambda2: float
    fiedler: np.ndarray
    rfmn_connected: bool
    n_links: int


@dataclass
class UdgSpectrum:
    """UDG(R) of one configuration: its links, their lengths and weights, its components and
    (connected only) lambda_2 and the Fiedler vector (else 0 and None)."""

    pairs: np.ndarray
    lengths: np.ndarray
    weights: np.ndarray
    n_components: int
    labels: np.ndarray
    lambda2: float
    fiedler: np.ndarray | None


def udg_spectrum(points, r: float, v0=None, state: dict | None = None) -> UdgSpectrum:
    """:class:`UdgSpectrum` at ``points`` (one pair query, one Laplacian for the components
    and the eigensolve; ``v0``, ``state``: :func:`fiedler`'s warm start)."""
    from scipy.sparse.csgraph import connected_components

    pts = np.asarray(points, dtype=np.float64)
    n = len(pts)
    pairs = udg_pairs(pts, r)
    d = pair_lengths(pts, pairs)
    a = edge_weights(d, r)
    lap = laplacian(n, pairs, a)
    k, lab = connected_components(lap, directed=False)
    lam2, v = fiedler(lap, v0, state=state) if k == 1 and n >= 2 else (0.0, None)
    return UdgSpectrum(pairs, d, a, int(k), lab, lam2, v)


def range_measures(points, r: float, fmn_graph=None, v0=None,
                   state: dict | None = None, spectrum: UdgSpectrum | None = None
                   ) -> RangeMeasures:
    """UDG(R) connectivity, lambda_2 (warm-started from ``v0``, the solver's ``state`` kept
    between calls: :func:`fiedler`) and RFMN(R) connectivity; ``spectrum``: UDG(R) at these
    points when already computed (the ``lambda2`` method's, shared with the recording)."""
    pts = np.asarray(points, dtype=np.float64)
    n = len(pts)
    sp_ = udg_spectrum(pts, r, v0, state) if spectrum is None else spectrum
    k, lab = sp_.n_components, sp_.labels
    largest = int(np.bincount(lab).max()) if n else 0
    v = sp_.fiedler
    if v is None:
        v = np.zeros(n) if v0 is None else np.asarray(v0)
    rfmn = True
    if fmn_graph is not None and n >= 2:
        e = fmn_graph.edges
        keep = e[pair_lengths(pts, e) <= r] if len(e) else e
        rfmn = components(n, keep)[0] == 1
    return RangeMeasures(k == 1, k, n - largest, sp_.lambda2, v, bool(rfmn), len(sp_.pairs))

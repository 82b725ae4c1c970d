"""The range-limited network of robots in motion: UDG(R), its weighted Laplacian and lambda_2.

``UDG(R)`` joins every pair of robots at distance ``<= R`` (a radio of range R; the same graph as
:func:`fmnbench.graphs.proximity.rgg`, built here with a k-d tree pair query because it runs
every step). Its weighted Laplacian has weights

    a_ij = exp(-d_ij^2 / (2 sigma^2))  for d_ij <= R,   0 beyond,

with ``sigma`` set by a weight of :data:`EDGE_WEIGHT_AT_RANGE` (0.2) at ``d = R``:
``sigma^2 = R^2 / (2 ln 5)``. Its algebraic connectivity ``lambda_2`` (second smallest
eigenvalue; 0 exactly when UDG(R) is disconnected) and Fiedler vector come from
:func:`fiedler`: inverse iteration on the sparse Laplacian, deflated against the constant
vector, warm-started from the previous step's Fiedler vector and preconditioned by an earlier
step's factorisation (the swarm changes little per step), ARPACK shift-invert when cold, a
dense ``eigh`` for small graphs. These are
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


def pair_lengths(points, pairs) -> np.ndarray:
    d = points[pairs[:, 0]] - points[pairs[:, 1]]
    return np.hypot(d[:, 0], d[:, 1])


def edge_weights(lengths, r: float) -> np.ndarray:
    """``a_ij`` of the module docstring for links of the given lengths (0 beyond ``r``)."""
    d = np.asarray(lengths, dtype=np.float64)
    return np.where(d <= r, np.exp(-d * d / (2.0 * sigma_squared(r))), 0.0)


def laplacian(n: int, pairs, weights):
    """The weighted graph Laplacian ``D - A`` as a scipy CSR matrix."""
    import scipy.sparse as sp

    i, j = pairs[:, 0], pairs[:, 1]
    a = sp.coo_matrix((np.concatenate([weights, weights]),
                       (np.concatenate([i, j]), np.concatenate([j, i]))), shape=(n, n)).tocsr()
    deg = np.asarray(a.sum(axis=1)).ravel()
    return (sp.diags(deg) - a).tocsr()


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

    Warm: preconditioned inverse iteration (PINVIT) ``y <- y - M (L y - rho(y) y)``, deflated
    against the constant vector, with ``M`` the sparse LU of ``L' + delta I`` (``delta`` = 1e-3
    of the largest degree) for the Laplacian ``L'`` of an earlier step kept in ``state``: the
    swarm changes little per step, so a stale factorisation is a good preconditioner and most
    steps need no new one. When ``M`` is fresh (``L' = L``) this is plain inverse iteration.
    Refactorised when the stale one does not reach the residual ``tol`` (times the largest
    degree) in 8 iterations. Cold, or not converged: ARPACK in shift-invert mode around
    ``-delta`` (``eigsh``, k = 2: the zero eigenvalue and lambda_2). Up to :data:`DENSE_MAX`
    vertices: a dense ``eigh``."""
    n = lap.shape[0]
    if n < 2:
        return 0.0, np.zeros(n)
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
            got = _pinvit(lap, state["lu"], y0, tol * scale, max_iter if fresh else 8)
            if got is not None:
                return got
    from scipy.sparse.linalg import eigsh

    start = np.ones(n) if v0 is None or len(v0) != n else np.asarray(v0) + 1.0 / math.sqrt(n)
    w, vec = eigsh(lap.tocsc(), k=2, sigma=-delta, which="LM", v0=start, tol=tol)
    order = np.argsort(w)
    v = vec[:, order[1]]
    return max(float(w[order[1]]), 0.0), v / np.linalg.norm(v)


def _pinvit(lap, lu, y, tol: float, iters: int):
    y = y.copy()
    ly = lap @ y
    rho = float(y @ ly)
    for _ in range(iters):
        y = y - lu.solve(ly - rho * y)
        y -= y.mean()
        y /= np.linalg.norm(y)
        ly = lap @ y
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


def range_measures(points, r: float, fmn_graph=None, v0=None,
                   state: dict | None = None) -> RangeMeasures:
    """UDG(R) connectivity, lambda_2 (warm-started from ``v0``, the solver's ``state`` kept
    between calls: :func:`fiedler`) and RFMN(R) connectivity."""
    pts = np.asarray(points, dtype=np.float64)
    n = len(pts)
    pairs = udg_pairs(pts, r)
    k, lab = components(n, pairs)
    largest = int(np.bincount(lab).max()) if n else 0
    if k == 1 and n >= 2:
        lam2, v = fiedler(laplacian(n, pairs, edge_weights(pair_lengths(pts, pairs), r)), v0,
                          state=state)
    else:
        lam2, v = 0.0, (np.zeros(n) if v0 is None else np.asarray(v0))
    rfmn = True
    if fmn_graph is not None and n >= 2:
        e = fmn_graph.edges
        keep = e[pair_lengths(pts, e) <= r] if len(e) else e
        rfmn = components(n, keep)[0] == 1
    return RangeMeasures(k == 1, k, n - largest, lam2, v, bool(rfmn), len(pairs))

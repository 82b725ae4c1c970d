"""Resilient routing reconfiguration (R3; Wang et al., SIGCOMM 2010) on an undirected graph.

Links ``edges[k] = (i, j)`` (i < j, the canonical order of :class:`fmnbench.Graph`) give two
arcs: ``2k`` is i→j and ``2k+1`` is j→i, each with capacity ``cap[k]``. For a demand ``d``
(n×n, zero diagonal; destinations T = the columns with positive demand) the offline LP is

    minimise μ over f[t, a] ≥ 0 (base flow to t), p[b, a] ≥ 0 (protection of arc b: a unit
    flow tail(b) → head(b) carrying nothing on either arc of b's link), π[a] ≥ 0, λ[a, l] ≥ 0
    s.t.  out_v(f[t]) − in_v(f[t]) = d[v, t]                      (v ≠ t)
          out_v(p[b]) − in_v(p[b]) = +1 at tail(b), −1 at head(b), 0 elsewhere
          Σ_t f[t, a] + F π[a] + Σ_l λ[a, l] ≤ μ cap(a)             (every arc a)
          cap[l] (p[2l, a] + p[2l+1, a]) ≤ π[a] + λ[a, l]           (every arc a, link l)

The last two rows are the LP dual of the worst case max Σ_l y_l cap[l] (p[2l, a] + p[2l+1, a])
over y ∈ [0, 1]^L, Σ y ≤ F (each failed link rerouting up to its capacity both ways), so μ
bounds the load of every arc under any ≤ F link failures (when μ ≤ 1). The matrices are built
with :mod:`scipy.sparse` Kronecker products (no loop over variables) and solved by HiGHS.

Online reconfiguration (R3's rule): when arc e fails, every remaining flow x (the base flows
and the protection flows of the other arcs) becomes x + x(e) ξ_e with x(e) = 0, where
ξ_e = p_e / (1 − p_e(e)) and p_e has its own entry zeroed. A failed link is its two arcs, failed
one after the other. Each step is a rank-one update restricted to the rows that use e.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field

import numpy as np

from .graph import Graph

__all__ = ["R3Plan", "FailureResult", "r3", "min_mlu", "check_demand", "check_capacity",
           "uniform_demand", "edge_connectivity", "incidence", "delivered_without_protection",
           "failure_sets"]

#: Below this, 1 − p_e(e) means p_e has no path left around e (more than F failures).
_DEAD = 1e-9


# ---- input checks ---------------------------------------------------------------------------
def _check_graph(graph) -> Graph:
    if not isinstance(graph, Graph):
        raise ValueError(f"graph must be a fmnbench Graph; got {type(graph).__name__}")
    if graph.n_edges == 0:
        raise ValueError("graph has no links; R3 needs a connected graph")
    return graph


def check_demand(demand, n: int) -> np.ndarray:
    """``demand`` as an (n, n) float array: finite, ≥ 0, zero diagonal, not all zero."""
    d = np.asarray(demand, dtype=np.float64)
    if d.shape != (n, n):
        raise ValueError(f"demand must be an ({n}, {n}) matrix for {n} vertices; got shape "
                         f"{d.shape}")
    if not np.isfinite(d).all() or (d < 0).any():
        raise ValueError("demand must be finite and >= 0")
    if np.any(np.diag(d) != 0):
        raise ValueError("demand must have a zero diagonal (no traffic from a vertex to itself)")
    if not d.any():
        raise ValueError("demand is all zero; nothing to route")
    return d


def check_capacity(capacity, n_edges: int) -> np.ndarray:
    """One capacity per link (a scalar is broadcast): finite and > 0."""
    c = np.asarray(capacity, dtype=np.float64)
    if c.ndim == 0:
        c = np.full(n_edges, float(c))
    if c.shape != (n_edges,):
        raise ValueError(f"capacity must be a scalar or one value per link ({n_edges}); got "
                         f"shape {c.shape}")
    if not np.isfinite(c).all() or (c <= 0).any():
        raise ValueError("capacity must be finite and > 0 on every link")
    return c


def _check_f(F) -> int:
    if isinstance(F, bool) or not isinstance(F, (int, np.integer)) or F < 1:
        raise ValueError(f"F (the number of link failures to protect against) must be an "
                         f"integer >= 1; got {F!r}")
    return int(F)


def uniform_demand(n: int, load: float = 1.0) -> np.ndarray:
    """All-to-all demand: every vertex sends ``load`` in total, split evenly over the others."""
    if n < 2:
        raise ValueError(f"uniform demand needs at least 2 vertices; got {n}")
    d = np.full((n, n), float(load) / (n - 1))
    np.fill_diagonal(d, 0.0)
    return d


def edge_connectivity(graph: Graph) -> int:
    """λ(G), the fewest links whose removal disconnects the graph (networkx; 0 if disconnected
    or a single vertex)."""
    import networkx as nx

    if graph.n_nodes < 2:
        return 0
    g = nx.Graph()
    g.add_nodes_from(range(graph.n_nodes))
    g.add_edges_from(graph.edges.tolist())
    return int(nx.edge_connectivity(g))


# ---- LP matrices ----------------------------------------------------------------------------
def incidence(edges: np.ndarray, n: int):
    """Node-arc incidence (n × 2E, CSR): +1 at each arc's tail, −1 at its head; and the tails
    and heads of the arcs (arc 2k = i→j, 2k+1 = j→i)."""
    import scipy.sparse as sp

    tail = np.empty(2 * len(edges), np.int64)
    head = np.empty_like(tail)
    tail[0::2], head[0::2] = edges[:, 0], edges[:, 1]
    tail[1::2], head[1::2] = edges[:, 1], edges[:, 0]
    a = np.arange(tail.size)
    N = sp.csr_matrix((np.r_[np.ones(a.size), -np.ones(a.size)], (np.r_[tail, head], np.r_[a, a])),
                      shape=(n, a.size))
    return N, tail, head


def _conservation(N, d: np.ndarray, dests: np.ndarray):
    """Rows of f's conservation (one per destination t and vertex v ≠ t) and their right side."""
    import scipy.sparse as sp

    n = N.shape[0]
    T = dests.size
    keep = np.ones((T, n), bool)
    keep[np.arange(T), dests] = False
    rows = np.flatnonzero(keep.ravel())
    A = sp.kron(sp.identity(T, format="csr"), N, format="csr")[rows]
    b = d[:, dests].T.ravel()[rows]
    return A, b


@dataclass(frozen=True, eq=False)
class FailureResult:
    """The routing after ``failed`` links went down and R3 reconfigured.

    ``flows`` (T × 2E): base flow per destination; ``destinations`` (T,); ``arc_load`` (2E,) =
    ``flows.sum(0)``; ``mlu``: max arc load / capacity; ``delivered``: fraction of the demand
    still delivered (1 unless a protection flow had no path left, i.e. more than F failures);
    ``seconds``: wall time of the reconfiguration."""

    failed: tuple
    flows: np.ndarray
    destinations: np.ndarray
    arc_load: np.ndarray
    mlu: float
    delivered: float
    protection: np.ndarray = field(repr=False)
    seconds: float = 0.0


@dataclass(frozen=True, eq=False)
class R3Plan:
    """The offline R3 solution: ``mu`` (the LP's bound on the post-failure MLU), base flows
    ``base`` (T × 2E) towards ``destinations``, protection flows ``protection`` (2E × 2E, row b
    for arc b), ``pi`` and the LP's timings (``build_seconds``, ``solve_seconds``)."""

    graph: Graph
    demand: np.ndarray
    F: int
    capacity: np.ndarray  # per link
    mu: float
    base: np.ndarray
    destinations: np.ndarray
    protection: np.ndarray
    pi: np.ndarray
    build_seconds: float
    solve_seconds: float
    n_variables: int
    n_constraints: int

    @property
    def arc_capacity(self) -> np.ndarray:
        return np.repeat(self.capacity, 2)

    def links(self, failed) -> list[int]:
        """Link indices of ``failed`` (pairs (i, j) in either order); ValueError for a pair that
        is not a link or is named twice."""
        edges = self.graph.edges
        index = {(int(i), int(j)): k for k, (i, j) in enumerate(edges.tolist())}
        out = []
        for pair in failed:
            try:
                i, j = (int(v) for v in pair)
            except (TypeError, ValueError):
                raise ValueError(f"a failed link must be a pair (i, j); got {pair!r}") from None
            k = index.get((min(i, j), max(i, j)))
            if k is None:
                raise ValueError(f"({i}, {j}) is not a link of the graph")
            if k in out:
                raise ValueError(f"link ({i}, {j}) is named twice")
            out.append(k)
        return out

    def fail(self, failed) -> FailureResult:
        """Fail the links ``failed`` (an iterable of (i, j)) one after another and reconfigure
        by R3's rule; the plan itself is unchanged."""
        links = self.links(failed)
        t0 = time.perf_counter()
        T = self.base.shape[0]
        X = np.vstack([self.base, self.protection])  # rows: T base flows, then 2E protections
        total = float(self.demand.sum())
        lost = 0.0
        dead = np.zeros(X.shape[1], bool)
        for k in links:
            for e in (2 * k, 2 * k + 1):
                lost += _reroute(X, T + e, e, T)
                dead[e] = True
                X[T + e] = 0.0  # the failed arc's own protection is gone
        flows = X[:T]
        load = flows.sum(0)
        seconds = time.perf_counter() - t0
        return FailureResult(tuple(map(tuple, self.graph.edges[links].tolist())), flows,
                             self.destinations, load, float((load / self.arc_capacity).max()),
                             1.0 - lost / total, X[T:], seconds)


def _reroute(X: np.ndarray, row_e: int, e: int, n_base: int) -> float:
    """One R3 step in place: move every row's traffic on arc ``e`` onto ξ_e (row ``row_e`` of
    ``X``). Returns the base traffic lost when ξ_e does not exist."""
    xi = X[row_e].copy()
    stay = 1.0 - xi[e]
    xi[e] = 0.0
    users = np.flatnonzero(X[:, e] > 0)
    users = users[users != row_e]
    amount = X[users, e].copy()
    X[:, e] = 0.0
    if stay <= _DEAD:
        return float(amount[users < n_base].sum())
    cols = np.flatnonzero(xi)
    X[np.ix_(users, cols)] += np.outer(amount, xi[cols] / stay)
    return 0.0


def r3(graph: Graph, demand, F: int = 1, capacity=1.0) -> R3Plan:
    """Solve R3's offline LP (module docstring) for ``graph``, ``demand`` (n×n) and ``F`` link
    failures; ``capacity`` per link (scalar or (E,)). Refuses a graph that is not
    (F+1)-edge-connected (ValueError naming λ and F)."""
    import scipy.sparse as sp

    graph = _check_graph(graph)
    F = _check_f(F)
    n, L = graph.n_nodes, graph.n_edges
    d = check_demand(demand, n)
    cap = check_capacity(capacity, L)
    lam = edge_connectivity(graph)
    if lam < F + 1:
        raise ValueError(f"graph is not (F+1)-edge-connected: edge connectivity λ = {lam} < "
                         f"F + 1 = {F + 1} (F = {F}); R3 cannot protect every set of F link "
                         "failures (augment the graph or lower F)")

    t0 = time.perf_counter()
    A = 2 * L
    N, tail, head = incidence(graph.edges, n)
    dests = np.flatnonzero(d.sum(0) > 0)
    T = dests.size
    acap = np.repeat(cap, 2)
    # Variable blocks: f (T*A) | p (A*A, row b then arc a) | mu | pi (A) | lam (A*L, a then l)
    nf, np_, nl = T * A, A * A, A * L
    o_p, o_mu, o_pi, o_lam = nf, nf + np_, nf + np_ + 1, nf + np_ + 1 + A
    nvar = o_lam + nl

    Af, bf = _conservation(N, d, dests)
    Ap = sp.kron(sp.identity(A, format="csr"), N, format="csr")
    bp = np.zeros((A, n))
    bp[np.arange(A), tail] = 1.0
    bp[np.arange(A), head] = -1.0
    A_eq = sp.block_diag([Af, Ap], format="csr")
    A_eq.resize(A_eq.shape[0], nvar)
    b_eq = np.r_[bf, bp.ravel()]

    # Arc rows: sum_t f[t,a] + F pi[a] + sum_l lam[a,l] - cap(a) mu <= 0
    a_idx = np.arange(A)
    r1 = np.r_[np.tile(a_idx, T), a_idx, a_idx, np.repeat(a_idx, L)]
    c1 = np.r_[np.arange(nf), np.full(A, o_mu), o_pi + a_idx, o_lam + np.arange(nl)]
    v1 = np.r_[np.ones(nf), -acap, np.full(A, float(F)), np.ones(nl)]
    # Link rows (a, l): cap[l] (p[2l,a] + p[2l+1,a]) - pi[a] - lam[a,l] <= 0
    aa, ll = np.repeat(a_idx, L), np.tile(np.arange(L), A)
    row2 = A + aa * L + ll
    r2 = np.r_[row2, row2, row2, row2]
    c2 = np.r_[o_p + (2 * ll) * A + aa, o_p + (2 * ll + 1) * A + aa, o_pi + aa, o_lam + aa * L + ll]
    v2 = np.r_[cap[ll], cap[ll], -np.ones(2 * aa.size)]
    A_ub = sp.csr_matrix((np.r_[v1, v2], (np.r_[r1, r2], np.r_[c1, c2])), shape=(A + A * L, nvar))
    b_ub = np.zeros(A + A * L)

    c = np.zeros(nvar)
    c[o_mu] = 1.0
    ub = np.full(nvar, np.inf)
    own = (np.arange(A)[:, None] // 2) == (np.arange(A)[None, :] // 2)  # p_b on b's own link
    ub[o_p:o_mu][own.ravel()] = 0.0
    t1 = time.perf_counter()
    from scipy.optimize import linprog

    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq,
                  bounds=np.column_stack([np.zeros(nvar), ub]), method="highs")
    if res.status != 0:
        raise RuntimeError(f"HiGHS did not solve the R3 LP: {res.message}")
    t2 = time.perf_counter()
    x = np.maximum(res.x, 0.0)
    return R3Plan(graph, d, F, cap, float(res.x[o_mu]), x[:nf].reshape(T, A), dests,
                  x[o_p:o_mu].reshape(A, A), x[o_pi:o_lam], t1 - t0, t2 - t1, nvar,
                  A_eq.shape[0] + A_ub.shape[0])


def delivered_without_protection(plan: R3Plan, links) -> float:
    """Fraction of the demand that still arrives when the links ``links`` (indices) fail and
    nothing reroutes: each vertex keeps splitting a destination's traffic over its out-arcs in
    proportion to the base flow, and what enters a failed arc is lost. Per destination t the
    arrival probability s solves s = P s + e_t (P: the split fractions on the surviving arcs)."""
    n = plan.graph.n_nodes
    _, tail, head = incidence(plan.graph.edges, n)
    alive = np.ones(tail.size, bool)
    for k in links:
        alive[2 * k] = alive[2 * k + 1] = False
    f = plan.base  # (T, A)
    T = f.shape[0]
    out = np.zeros((T, n))
    np.add.at(out, (slice(None), tail), f)
    P = np.zeros((T, n, n))
    tt = np.repeat(np.arange(T), tail.size)
    frac = np.where(out[:, tail] > 0, f / np.where(out[:, tail] > 0, out[:, tail], 1), 0)
    frac = frac * alive
    np.add.at(P, (tt, np.tile(tail, T), np.tile(head, T)), frac.ravel())
    P[np.arange(T), plan.destinations, :] = 0.0
    b = np.zeros((T, n))
    b[np.arange(T), plan.destinations] = 1.0
    M = np.eye(n)[None] - P
    try:
        s = np.linalg.solve(M, b[..., None])[..., 0]
    except np.linalg.LinAlgError:  # a closed loop of flow: take the least-squares arrival
        s = np.stack([np.linalg.lstsq(M[i], b[i], rcond=None)[0] for i in range(T)])
    s = np.clip(s, 0.0, 1.0)
    got = (plan.demand[:, plan.destinations].T * s).sum()
    return float(got / plan.demand.sum())


def min_mlu(graph: Graph, demand, capacity=1.0, failed=()) -> tuple[float, float]:
    """The optimal (minimum) maximum link utilisation of ``demand`` on ``graph`` without the
    links ``failed`` (pairs (i, j)): a destination-aggregated multicommodity flow LP, solved by
    HiGHS. Returns ``(mlu, seconds)`` (``inf`` when some demand can no longer be routed)."""
    import scipy.sparse as sp

    graph = _check_graph(graph)
    n, L = graph.n_nodes, graph.n_edges
    d = check_demand(demand, n)
    cap = check_capacity(capacity, L)
    t0 = time.perf_counter()
    index = {tuple(e): k for k, e in enumerate(graph.edges.tolist())}
    down = np.zeros(L, bool)
    for i, j in failed:
        k = index.get((min(int(i), int(j)), max(int(i), int(j))))
        if k is None:
            raise ValueError(f"({i}, {j}) is not a link of the graph")
        down[k] = True
    keep = np.flatnonzero(~down)
    edges = graph.edges[keep]
    A = 2 * len(keep)
    N, _, _ = incidence(edges, n)
    dests = np.flatnonzero(d.sum(0) > 0)
    T = dests.size
    Af, bf = _conservation(N, d, dests)
    nf = T * A
    A_eq = sp.hstack([Af, sp.csr_matrix((Af.shape[0], 1))], format="csr")
    a_idx = np.arange(A)
    A_ub = sp.csr_matrix((np.r_[np.ones(nf), -np.repeat(cap[keep], 2)],
                          (np.r_[np.tile(a_idx, T), a_idx], np.r_[np.arange(nf), np.full(A, nf)])),
                         shape=(A, nf + 1))
    c = np.zeros(nf + 1)
    c[-1] = 1.0
    from scipy.optimize import linprog

    res = linprog(c, A_ub=A_ub, b_ub=np.zeros(A), A_eq=A_eq, b_eq=bf, bounds=(0, None),
                  method="highs")
    seconds = time.perf_counter() - t0
    if res.status == 2:  # infeasible: a destination cut off
        return float("inf"), seconds
    if res.status != 0:
        raise RuntimeError(f"HiGHS did not solve the LP: {res.message}")
    return float(res.x[-1]), seconds


def failure_sets(n_links: int, F: int, limit: int, rng=None) -> tuple[list[tuple], bool]:
    """Every set of 1..F link indices when there are at most ``limit``, else ``limit`` distinct
    sets drawn with ``rng`` (sizes 1..F in proportion to their counts). Returns
    ``(sets, sampled)``."""
    from math import comb

    total = sum(comb(n_links, k) for k in range(1, F + 1))
    if total <= limit:
        return [s for k in range(1, F + 1) for s in itertools.combinations(range(n_links), k)], \
            False
    if rng is None:
        raise ValueError("too many failure sets to enumerate; give a random generator")
    sizes = np.array([comb(n_links, k) for k in range(1, F + 1)], float)
    seen, out = set(), []
    while len(out) < limit:
        k = int(rng.choice(np.arange(1, F + 1), p=sizes / sizes.sum()))
        s = tuple(sorted(rng.choice(n_links, size=k, replace=False).tolist()))
        if s not in seen:
            seen.add(s)
            out.append(s)
    return out, True

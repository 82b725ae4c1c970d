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
bounds the load of every arc under any ≤ F link failures (when μ ≤ 1). The LP, and the reduced
forms with the same optimum used for a symmetric demand, are built and solved in
:mod:`fmnbench.routing.r3_lp` (scipy.sparse matrices, HiGHS through highspy).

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

from ..core.graph import Graph

__all__ = ["R3Plan", "FailureResult", "r3", "check_lp_size", "MAX_VARIABLES", "min_mlu",
           "check_demand", "check_capacity", "uniform_demand", "edge_connectivity",
           "delivered_without_protection", "failure_sets"]

#: Below this, 1 − p_e(e) means p_e has no path left around e (more than F failures).
_DEAD = 1e-9
#: Default bound on the LP's variables (``fmnbench.routing.r3_lp.lp_variables``) beyond which
#: ``r3`` refuses. R3 is a local-domain method: the densest 50-robot FMN domain's LPs have
#: 1.7e4 (F = 1, 0.5 s) to 7.4e4 (F = 2, 2 s) variables; the LP grows as destinations × links
#: (a whole 1000-robot FMN at F = 1: ~1e7 variables, beyond 10 minutes and 4 GB), so 3e5 keeps
#: a solve within about a minute.
MAX_VARIABLES = 300_000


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


@dataclass(frozen=True, eq=False)
class FailureResult:
    """The routing after ``failed`` links went down and R3 reconfigured.

    ``flows`` (T × 2E): base flow per destination; ``destinations`` (T,); ``arc_load`` (2E,) =
    ``flows.sum(0)``; ``mlu``: max arc load / capacity; ``delivered``: fraction of the demand
    still delivered (1 unless a protection flow had no path left, i.e. more than F failures);
    ``seconds``: wall time of the reconfiguration; ``protection`` (2E × 2E): the protection
    flows after it (assembled on first use)."""

    failed: tuple
    flows: np.ndarray
    destinations: np.ndarray
    arc_load: np.ndarray
    mlu: float
    delivered: float
    seconds: float
    _plan_protection: np.ndarray = field(repr=False)
    _changed: tuple = field(repr=False)  # (protection rows, their new values)

    @property
    def protection(self) -> np.ndarray:
        out = self._plan_protection.copy()
        rows, values = self._changed
        out[rows] = values
        return out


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
    symmetric: bool = False  # solved in the reduced form for a symmetric demand

    def __post_init__(self):
        # Failover reads the flows as one matrix (base rows, then protection rows) and looks
        # links up by their end points; both are built once here, not per failure.
        stacked = np.vstack([self.base, self.protection])
        stacked.setflags(write=False)
        object.__setattr__(self, "_stacked", stacked)
        arc_capacity = np.repeat(self.capacity, 2)
        arc_capacity.setflags(write=False)
        object.__setattr__(self, "_arc_capacity", arc_capacity)
        object.__setattr__(self, "_index", {(i, j): k for k, (i, j)
                                            in enumerate(self.graph.edges.tolist())})

    @property
    def arc_capacity(self) -> np.ndarray:
        return self._arc_capacity

    def links(self, failed) -> list[int]:
        """Link indices of ``failed`` (pairs (i, j) in either order); ValueError for a pair that
        is not a link or is named twice."""
        out = []
        for pair in failed:
            try:
                i, j = (int(v) for v in pair)
            except (TypeError, ValueError):
                raise ValueError(f"a failed link must be a pair (i, j); got {pair!r}") from None
            k = self._index.get((min(i, j), max(i, j)))
            if k is None:
                raise ValueError(f"({i}, {j}) is not a link of the graph")
            if k in out:
                raise ValueError(f"link ({i}, {j}) is named twice")
            out.append(k)
        return out

    def fail(self, failed) -> FailureResult:
        """Fail the links ``failed`` (an iterable of (i, j)) one after another and reconfigure
        by R3's rule; the plan itself is unchanged.

        Only the flows that cross a failed arc, and the failed arcs' own protection flows (the
        ξ's), ever change: a step rewrites only the flows on its arc, so a flow that crosses no
        failed arc is never touched and never starts to cross one. The update runs on those
        rows, copied out of the plan."""
        links = self.links(failed)
        t0 = time.perf_counter()
        S = self._stacked  # rows: T base flows, then 2E protection flows
        T = self.base.shape[0]
        arcs = np.array([a for k in links for a in (2 * k, 2 * k + 1)], np.int64)
        touched = S[:, arcs].any(axis=1)
        touched[T + arcs] = True
        rows = np.flatnonzero(touched)
        W = S[rows]
        n_base = int(np.searchsorted(rows, T))
        own = np.searchsorted(rows, T + arcs)  # local rows of the failed arcs' protection
        lost = 0.0
        for e, row_e in zip(arcs.tolist(), own.tolist()):
            lost += _reroute(W, row_e, e, n_base)
            W[row_e] = 0.0  # the failed arc's own protection is gone
        flows = self.base.copy()
        flows[rows[:n_base]] = W[:n_base]
        load = flows.sum(0)
        mlu = float((load / self._arc_capacity).max())
        seconds = time.perf_counter() - t0
        total = float(self.demand.sum())
        return FailureResult(tuple(map(tuple, self.graph.edges[links].tolist())), flows,
                             self.destinations, load, mlu, 1.0 - lost / total, seconds,
                             self.protection, (rows[n_base:] - T, W[n_base:]))


def _reroute(X: np.ndarray, row_e: int, e: int, n_base: int) -> float:
    """One R3 step in place: move every row's traffic on arc ``e`` onto ξ_e (row ``row_e`` of
    ``X``; rows below ``n_base`` are base flows). Returns the base traffic lost when ξ_e does
    not exist."""
    col = X[:, e]  # a view: zeroing it takes e out of every flow
    users = np.flatnonzero(col)
    xi = X[row_e]
    stay = 1.0 - xi[e]
    amount = col[users]
    col[:] = 0.0
    keep = users != row_e
    users, amount = users[keep], amount[keep]
    if stay <= _DEAD:
        return float(amount[users < n_base].sum())
    cols = np.flatnonzero(xi)
    X[users[:, None], cols] += amount[:, None] * (xi[cols] / stay)
    return 0.0


def check_lp_size(n_dest: int, n_links: int, F: int, symmetric: bool,
                  max_variables) -> int:
    """The LP's variable count; ValueError (one line, pointing to the local domains and the
    wide-area layer) when it exceeds ``max_variables`` (None: no bound)."""
    from .r3_lp import lp_variables

    nvar = lp_variables(n_dest, n_links, F, symmetric)
    if max_variables is not None and nvar > max_variables:
        raise ValueError(
            f"R3 LP too large: {nvar:,} variables ({n_dest} destinations x {2 * n_links} arcs, "
            f"F = {F}) > max_variables = {max_variables:,}; R3 protects one local domain: "
            "split the graph with fb.local_domains(graph, size=50) and route between domains "
            f"with fb.wide_area(graph, F={F}), or pass max_variables=None to solve it anyway")
    return nvar


def r3(graph: Graph, demand, F: int = 1, capacity=1.0, *, reduce: bool = True,
       max_variables: int | None = MAX_VARIABLES) -> R3Plan:
    """Solve R3's offline LP (module docstring) for ``graph``, ``demand`` (n×n) and ``F`` link
    failures; ``capacity`` per link (scalar or (E,)). Refuses a graph that is not
    (F+1)-edge-connected (ValueError naming λ and F). A symmetric demand is solved in a
    reduced form with the same optimum (:mod:`fmnbench.routing.r3_lp`: cutting planes for
    F = 1, the symmetric LP for F >= 2) unless ``reduce`` is False; any other demand in the
    form written above. An LP of more than ``max_variables`` variables (default
    :data:`MAX_VARIABLES`; None: no bound) is refused before anything is built."""
    graph = _check_graph(graph)
    F = _check_f(F)
    n, L = graph.n_nodes, graph.n_edges
    d = check_demand(demand, n)
    cap = check_capacity(capacity, L)
    if max_variables is not None and (isinstance(max_variables, bool) or not isinstance(
            max_variables, (int, np.integer)) or max_variables < 1):
        raise ValueError(f"max_variables must be an integer >= 1 or None; got "
                         f"{max_variables!r}")
    check_lp_size(int((d.sum(0) > 0).sum()), L, F,
                  bool(reduce) and bool(np.array_equal(d, d.T)), max_variables)
    lam = edge_connectivity(graph)
    if lam < F + 1:
        raise ValueError(f"graph is not (F+1)-edge-connected: edge connectivity λ = {lam} < "
                         f"F + 1 = {F + 1} (F = {F}); R3 cannot protect every set of F link "
                         "failures (augment the graph or lower F)")

    from .r3_lp import lp_full, lp_symmetric, solve_lp, solve_one_failure

    t0 = time.perf_counter()
    symmetric = bool(reduce) and bool(np.array_equal(d, d.T))
    dests = np.flatnonzero(d.sum(0) > 0)
    if symmetric and F == 1:
        mu, base, protection, pi, nvar, nrows, _ = solve_one_failure(graph, d, cap)
        t1 = t0  # the master's matrices are built as part of the method
    else:
        lp = lp_symmetric(graph, d, F, cap) if symmetric else lp_full(graph, d, F, cap)
        c, A_ub, A_eq, b_eq, ub, unpack = lp
        t1 = time.perf_counter()
        status, x = solve_lp(c, A_ub, A_eq, b_eq, ub)
        if status != "Optimal":
            raise RuntimeError(f"HiGHS did not solve the R3 LP: {status}")
        mu, base, protection, pi = unpack(np.maximum(x, 0.0))
        nvar, nrows = c.size, A_eq.shape[0] + A_ub.shape[0]
    t2 = time.perf_counter()
    return R3Plan(graph, d, F, cap, float(mu), base, dests, protection, pi, t1 - t0, t2 - t1,
                  nvar, nrows, symmetric)


def delivered_without_protection(plan: R3Plan, links) -> float:
    """Fraction of the demand that still arrives when the links ``links`` (indices) fail and
    nothing reroutes: each vertex keeps splitting a destination's traffic over its out-arcs in
    proportion to the base flow, and what enters a failed arc is lost. Per destination t the
    arrival probability s solves s = P s + e_t (P: the split fractions on the surviving arcs)."""
    n = plan.graph.n_nodes
    from .r3_lp import incidence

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
    from .r3_lp import min_mlu_lp, solve_lp

    c, A_ub, A_eq, bf = min_mlu_lp(graph.edges[keep], n, d, cap[keep])
    status, x = solve_lp(c, A_ub, A_eq, bf, np.full(c.size, np.inf))
    seconds = time.perf_counter() - t0
    if status == "Infeasible":  # a destination cut off
        return float("inf"), seconds
    if status != "Optimal":
        raise RuntimeError(f"HiGHS did not solve the LP: {status}")
    return float(x[-1]), seconds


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

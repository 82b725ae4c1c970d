"""The linear programs behind R3 (:mod:`fmnbench.routing.r3_plan`) and how they are solved.

Three forms of the same offline LP (see :mod:`fmnbench.routing.r3_plan` for its statement):

* :func:`lp_full`: written exactly as stated (any demand);
* :func:`lp_symmetric`: for a symmetric demand, with the same optimum and a third of the size
  (symmetric protection flows and per-link π, λ; no λ when F = 1);
* :func:`solve_one_failure`: for a symmetric demand and F = 1, a cutting-plane method that
  never writes the protection flows as LP variables. With F = 1 the protection constraints say
  only that, for each link l = (i, j), a unit i→j flow avoiding l fits under the capacities
  π[k] / cap[l]: by max-flow/min-cut, Σ_{k ∈ C} π[k] >= cap[l] for every cut C of G − l
  separating i from j. The master LP (base flows, μ, π and the cuts found so far) is re-solved
  from its last basis after each round of cuts; the cuts come from a maximum-flow kernel
  (:mod:`fmnbench.kernels.flows`) that also returns the detour flows at the end. On the densest
  50-robot FMN domain of bench/bench_r3.py (169 links) this takes 0.5 s where the symmetric LP
  takes 2.0 s (dual simplex on 74 k variables).

All are solved by HiGHS's dual simplex through highspy, without presolve (on these flow LPs
presolve costs more than it saves: 0.85 s against 0.47 s on a 146-link domain).
"""

from __future__ import annotations

import numpy as np

from ..core.graph import Graph

__all__ = ["solve_lp", "incidence", "conservation", "lp_full", "lp_symmetric",
           "solve_one_failure", "min_mlu_lp", "lp_variables"]

#: Relative shortfall of a detour flow below its target that still counts as complete.
CUT_TOL = 1e-9
#: Rounds of cuts before the cutting-plane method gives up (it has needed at most 6).
MAX_ROUNDS = 200


def lp_variables(n_dest: int, n_links: int, F: int, symmetric: bool = True) -> int:
    """Variables of the LP :func:`fmnbench.r3` solves for ``n_dest`` destinations, ``n_links``
    links and ``F`` (the cutting-plane master for F = 1; the cuts are rows)."""
    A, L = 2 * n_links, n_links
    if not symmetric:
        return n_dest * A + A * A + 1 + A + A * L
    if F == 1:
        return n_dest * A + 1 + L
    return n_dest * A + L * A + 1 + L + L * (L - 1)


def _highs(c, M, row_lo, row_hi, col_ub):
    """A silent HiGHS instance holding min c·x s.t. row_lo <= M x <= row_hi, 0 <= x <= col_ub."""
    import highspy
    import highspy.highs

    M = M.tocsc()
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = c.size, M.shape[0]
    lp.col_cost_ = np.asarray(c, np.float64)
    lp.col_lower_ = np.zeros(c.size)
    lp.col_upper_ = np.asarray(col_ub, np.float64)
    lp.row_lower_ = np.asarray(row_lo, np.float64)
    lp.row_upper_ = np.asarray(row_hi, np.float64)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = M.indptr
    lp.a_matrix_.index_ = M.indices
    lp.a_matrix_.value_ = M.data
    # highspy.Highs() enables its callbacks on construction, which prints HiGHS's banner to
    # stdout before output_flag can be set; its base class does not.
    h = getattr(highspy.highs, "_Highs", highspy.Highs)()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("presolve", "off")
    h.setOptionValue("threads", 1)
    h.passModel(lp)
    return h


def _run(h) -> tuple[str, np.ndarray | None]:
    h.run()
    status = h.modelStatusToString(h.getModelStatus())
    if status != "Optimal":
        return status, None
    return status, np.array(h.getSolution().col_value)


def solve_lp(c, A_ub, A_eq, b_eq, ub) -> tuple[str, np.ndarray | None]:
    """min c·x s.t. A_ub x <= 0, A_eq x = b_eq, 0 <= x <= ub. Returns HiGHS's model status
    ("Optimal", "Infeasible", ...) and the solution (None unless optimal)."""
    import scipy.sparse as sp

    n_ub = A_ub.shape[0]
    M = sp.vstack([A_eq, A_ub])
    h = _highs(c, M, np.r_[b_eq, np.full(n_ub, -np.inf)], np.r_[b_eq, np.zeros(n_ub)], ub)
    return _run(h)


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


def conservation(N, d: np.ndarray, dests: np.ndarray):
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




def _setting(graph: Graph, d: np.ndarray, cap: np.ndarray):
    """What every form starts from: n, L, A = 2L, the incidence (N, tails, heads), the
    destinations and their count, the arc capacities."""
    n, L = graph.n_nodes, graph.n_edges
    N, tail, head = incidence(graph.edges, n)
    dests = np.flatnonzero(d.sum(0) > 0)
    return n, L, 2 * L, N, tail, head, dests, dests.size, np.repeat(cap, 2)


def lp_full(graph: Graph, d: np.ndarray, F: int, cap: np.ndarray):
    """The LP exactly as in the module docstring (any demand): returns the objective, A_ub
    (right side 0), A_eq, b_eq, the variables' upper bounds and a function taking the solution
    to (μ, base flows, protection flows (2E × 2E), π)."""
    import scipy.sparse as sp

    n, L, A, N, tail, head, dests, T, acap = _setting(graph, d, cap)
    # Variable blocks: f (T*A) | p (A*A, row b then arc a) | mu | pi (A) | lam (A*L, a then l)
    nf, np_, nl = T * A, A * A, A * L
    o_p, o_mu, o_pi, o_lam = nf, nf + np_, nf + np_ + 1, nf + np_ + 1 + A
    nvar = o_lam + nl

    Af, bf = conservation(N, d, dests)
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

    c = np.zeros(nvar)
    c[o_mu] = 1.0
    ub = np.full(nvar, np.inf)
    own = (np.arange(A)[:, None] // 2) == (np.arange(A)[None, :] // 2)  # p_b on b's own link
    ub[o_p:o_mu][own.ravel()] = 0.0

    def unpack(x):
        return x[o_mu], x[:nf].reshape(T, A), x[o_p:o_mu].reshape(A, A), x[o_pi:o_lam]

    return c, A_ub, A_eq, b_eq, ub, unpack


def lp_symmetric(graph: Graph, d: np.ndarray, F: int, cap: np.ndarray):
    """The same LP for a symmetric demand, with the same optimum μ and a third of the size.

    Reversing every flow of a feasible point (base traffic u→v becomes v→u, which d = dᵀ
    allows; p of arc j→i becomes the reverse of p of i→j; π, λ swap between a link's two arcs)
    gives a feasible point with the same μ, so by convexity their average is an optimum with
    (i) p[2l+1] the reverse of p[2l] and (ii) π, λ equal on a link's two arcs. Under (i) the
    rows (a, l) and (a ^ 1, l) coincide: cap[l] times the traffic of p[2l] on both arcs of a's
    link. And the row (a, l) on a's own link is 0 <= π + λ (p avoids its own link), dropped.
    For F = 1 the worst case is a single link, so λ = 0 at an optimum (π = the largest term)
    and λ is left out. Variables: f (T*2E) | q = p[2l] (E*2E) | μ | π per link (E) |
    λ[k, l], l ≠ k (E*(E-1), F >= 2 only)."""
    import scipy.sparse as sp

    n, L, A, N, tail, head, dests, T, acap = _setting(graph, d, cap)
    nf, nq = T * A, L * A
    nl = L * (L - 1) if F >= 2 else 0
    o_q, o_mu, o_pi, o_lam = nf, nf + nq, nf + nq + 1, nf + nq + 1 + L
    nvar = o_lam + nl

    Af, bf = conservation(N, d, dests)
    Aq = sp.kron(sp.identity(L, format="csr"), N, format="csr")
    bq = np.zeros((L, n))
    bq[np.arange(L), graph.edges[:, 0]] = 1.0
    bq[np.arange(L), graph.edges[:, 1]] = -1.0
    A_eq = sp.block_diag([Af, Aq], format="csr")
    A_eq.resize(A_eq.shape[0], nvar)
    b_eq = np.r_[bf, bq.ravel()]

    # Link pairs (k, l), l != k, in k-major order: the row and the λ column of each.
    kk = np.repeat(np.arange(L), L)
    ll = np.tile(np.arange(L), L)
    off = kk != ll
    kk, ll = kk[off], ll[off]
    pair = np.arange(kk.size)
    # Arc rows a: sum_t f[t,a] + F pi[k] + sum_l lam[k,l] - cap(a) mu <= 0, k = a // 2
    a_idx = np.arange(A)
    r1 = [np.tile(a_idx, T), a_idx, a_idx]
    c1 = [np.arange(nf), np.full(A, o_mu), o_pi + a_idx // 2]
    v1 = [np.ones(nf), -acap, np.full(A, float(F))]
    if nl:
        r1 += [2 * kk, 2 * kk + 1]
        c1 += [o_lam + pair, o_lam + pair]
        v1 += [np.ones(nl), np.ones(nl)]
    # Link rows (k, l): cap[l] (q[l, 2k] + q[l, 2k+1]) - pi[k] (- lam[k, l]) <= 0
    row2 = A + pair
    r2 = [row2, row2, row2]
    c2 = [o_q + ll * A + 2 * kk, o_q + ll * A + 2 * kk + 1, o_pi + kk]
    v2 = [cap[ll], cap[ll], -np.ones(pair.size)]
    if nl:
        r2.append(row2)
        c2.append(o_lam + pair)
        v2.append(-np.ones(nl))
    A_ub = sp.csr_matrix((np.concatenate(v1 + v2), (np.concatenate(r1 + r2),
                                                    np.concatenate(c1 + c2))),
                         shape=(A + pair.size, nvar))

    c = np.zeros(nvar)
    c[o_mu] = 1.0
    ub = np.full(nvar, np.inf)
    q_own = np.zeros((L, A), bool)  # q[l] carries nothing on link l
    q_own[np.arange(L), 2 * np.arange(L)] = q_own[np.arange(L), 2 * np.arange(L) + 1] = True
    ub[o_q:o_mu][q_own.ravel()] = 0.0
    rev = np.arange(A) ^ 1

    def unpack(x):
        q = x[o_q:o_mu].reshape(L, A)
        p = np.empty((A, A))
        p[0::2], p[1::2] = q, q[:, rev]
        return x[o_mu], x[:nf].reshape(T, A), p, np.repeat(x[o_pi:o_lam], 2)

    return c, A_ub, A_eq, b_eq, ub, unpack


def min_mlu_lp(edges: np.ndarray, n: int, d: np.ndarray, cap: np.ndarray):
    """The min-MLU multicommodity flow LP (destination-aggregated) on links ``edges`` with
    capacities ``cap``: (c, A_ub, A_eq, b_eq); the last variable is the MLU."""
    import scipy.sparse as sp

    A = 2 * len(edges)
    N, _, _ = incidence(edges, n)
    dests = np.flatnonzero(d.sum(0) > 0)
    T = dests.size
    Af, bf = conservation(N, d, dests)
    nf = T * A
    A_eq = sp.hstack([Af, sp.csr_matrix((Af.shape[0], 1))], format="csr")
    a_idx = np.arange(A)
    A_ub = sp.csr_matrix((np.r_[np.ones(nf), -np.repeat(cap, 2)],
                          (np.r_[np.tile(a_idx, T), a_idx], np.r_[np.arange(nf), np.full(A, nf)])),
                         shape=(A, nf + 1))
    c = np.zeros(nf + 1)
    c[-1] = 1.0
    return c, A_ub, A_eq, bf


# ---- F = 1 by cutting planes ------------------------------------------------------------------
def _vertex_csr(edges: np.ndarray, n: int):
    """Per vertex, its (neighbour, link) pairs: indptr, neighbour, link (int32)."""
    ends = np.r_[edges[:, 0], edges[:, 1]]
    other = np.r_[edges[:, 1], edges[:, 0]]
    link = np.r_[np.arange(len(edges)), np.arange(len(edges))]
    order = np.argsort(ends, kind="stable")
    indptr = np.zeros(n + 1, np.int32)
    np.cumsum(np.bincount(ends, minlength=n), out=indptr[1:])
    return indptr, other[order].astype(np.int32), link[order].astype(np.int32)


class _Detours:
    """Scratch and inputs of :func:`fmnbench.kernels.flows.detour_max_flows` for one graph."""

    def __init__(self, edges: np.ndarray, n: int, target: np.ndarray):
        from ..core.runtime import ensure_init

        ensure_init()
        L = len(edges)
        self.csr = _vertex_csr(edges, n)
        self.ends = np.ascontiguousarray(edges, np.int32)
        self.target = np.ascontiguousarray(target, np.float64)
        self.flow = np.zeros((L, L))
        self.value = np.zeros(L)
        self.side = np.zeros((L, n), np.int32)
        self.scratch = [np.zeros((L, n), np.int32) for _ in range(3)]

    def __call__(self, capacity: np.ndarray):
        from ..kernels.flows import detour_max_flows

        cap = np.ascontiguousarray(capacity, np.float64)
        floor = 1e-13 * max(float(cap.max()), 1e-300)
        detour_max_flows(*self.csr, self.ends, cap, self.target, self.flow, self.value,
                         self.side, *self.scratch, floor, CUT_TOL)
        return self.flow, self.value, self.side


def _cut_rows(cross: np.ndarray, o_pi: int, nvar: int):
    """One row Σ_{k in cut} π[k] per row of the boolean (cuts × links) matrix ``cross``."""
    import scipy.sparse as sp

    r, k = np.nonzero(cross)
    return sp.csr_matrix((np.ones(r.size), (r, o_pi + k)), shape=(cross.shape[0], nvar))


def solve_one_failure(graph: Graph, d: np.ndarray, cap: np.ndarray):
    """R3's LP for F = 1 and a symmetric demand by cutting planes (module docstring).

    Returns (μ, base flows (T × 2E), protection flows (2E × 2E), π per arc, n_variables,
    n_constraints, rounds). μ is that of the plan returned: the base flows of the last master
    LP and the detour flows of the kernel, scaled to unit value, with π the largest detour load
    per link; it is within ``CUT_TOL`` (relative) of the LP optimum."""
    import scipy.sparse as sp

    n, L, A, N, _, _, dests, T, acap = _setting(graph, d, cap)
    E = graph.edges
    nf = T * A
    o_mu, o_pi = nf, nf + 1
    nvar = o_pi + L
    Af, bf = conservation(N, d, dests)
    Af.resize(Af.shape[0], nvar)
    a_idx = np.arange(A)
    # Arc rows: sum_t f[t,a] + pi[a // 2] - cap(a) mu <= 0
    arc = sp.csr_matrix((np.r_[np.ones(nf), -acap, np.ones(A)],
                         (np.r_[np.tile(a_idx, T), a_idx, a_idx],
                          np.r_[np.arange(nf), np.full(A, o_mu), o_pi + a_idx // 2])),
                        shape=(A, nvar))
    # First cuts: the links at each end of l (other than l) carry its whole detour.
    at = np.zeros((n, L), bool)
    at[E[:, 0], np.arange(L)] = at[E[:, 1], np.arange(L)] = True
    star = np.r_[at[E[:, 0]], at[E[:, 1]]]  # (2L, L): row l and L + l for link l's two ends
    star[np.arange(L), np.arange(L)] = star[L + np.arange(L), np.arange(L)] = False
    star_rhs = np.r_[cap, cap]
    seen = {}
    for row, rhs in zip(np.packbits(star, axis=1), star_rhs):
        key = row.tobytes()
        seen[key] = max(seen.get(key, 0.0), rhs)
    keys = list(seen)
    cuts = np.unpackbits(np.frombuffer(b"".join(keys), np.uint8).reshape(len(keys), -1),
                         axis=1, count=L).astype(bool)
    rhs = np.array([seen[k] for k in keys])
    M = sp.vstack([Af, arc, _cut_rows(cuts, o_pi, nvar)])
    c = np.zeros(nvar)
    c[o_mu] = 1.0
    h = _highs(c, M, np.r_[bf, np.full(A, -np.inf), rhs],
               np.r_[bf, np.zeros(A), np.full(rhs.size, np.inf)], np.full(nvar, np.inf))
    detours = _Detours(E, n, cap)
    cross_of = E  # a cut crosses link k when exactly one end of k is on the source side
    rounds = 0
    while True:
        rounds += 1
        status, x = _run(h)
        if status != "Optimal":
            raise RuntimeError(f"HiGHS did not solve the R3 master LP: {status}")
        pi = np.maximum(x[o_pi:], 0.0)
        flow, value, side = detours(pi)
        short = np.flatnonzero(value < cap * (1.0 - CUT_TOL))
        if short.size == 0:
            break
        cross = side[short][:, cross_of[:, 0]] != side[short][:, cross_of[:, 1]]
        cross[np.arange(short.size), short] = False
        new_rows, new_rhs = [], []
        for row, l in zip(cross, short):
            key = np.packbits(row).tobytes()
            if seen.get(key, -np.inf) < cap[l]:
                seen[key] = cap[l]
                new_rows.append(row)
                new_rhs.append(cap[l])
        if not new_rows or rounds >= MAX_ROUNDS:
            if rounds >= MAX_ROUNDS:
                raise RuntimeError(f"R3 cutting planes did not converge in {MAX_ROUNDS} rounds")
            break  # every violated cut is already in: what is left is round-off
        if rounds == 1:
            # From a warm basis after new cuts, devex pricing beats the default dual steepest
            # edge, which starts by recomputing its weights (0.17 s against 0.45 s for the
            # second round on the 169-link domain).
            h.setOptionValue("simplex_dual_edge_weight_strategy", 1)
        R = _cut_rows(np.array(new_rows), o_pi, nvar)
        k = len(new_rhs)
        h.addRows(k, np.array(new_rhs), np.full(k, np.inf), R.nnz,
                  R.indptr.astype(np.int32), R.indices.astype(np.int32), R.data)
    if (value <= 0).any():
        raise RuntimeError("R3 cutting planes left a link without a detour")
    base = np.maximum(x[:nf], 0.0).reshape(T, A)
    unit = flow / value[:, None]  # (L, L): detour of link l, signed per link
    q = np.zeros((L, A))
    q[:, 0::2] = np.maximum(unit, 0.0)
    q[:, 1::2] = np.maximum(-unit, 0.0)
    protection = np.empty((A, A))
    protection[0::2], protection[1::2] = q, q[:, np.arange(A) ^ 1]
    pi_link = (np.abs(unit) * cap[:, None]).max(axis=0)  # largest detour load on each link
    mu = float(((base.sum(0) + np.repeat(pi_link, 2)) / acap).max())
    return (mu, base, protection, np.repeat(pi_link, 2), nvar, h.getNumRow(), rounds)

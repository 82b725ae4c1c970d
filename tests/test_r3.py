"""R3 (fb.r3, in fmnbench.routing.r3_plan) against independent oracles: hand-derived μ of a ring
and of a complete graph, the robust LP written out with one constraint per failure set (the
vertices of {y ∈ [0,1]^L : Σy ≤ F} are the 0/1 vectors with at most F ones) for grids and random
graphs, and the invariants of the reconfigured flows for every failure set of small graphs; the
reduced forms of the LP (fmnbench.routing.r3_lp) against the LP written verbatim and the
enumerated one, and the detour max-flow kernel against networkx."""

from __future__ import annotations

import itertools

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

import fmnbench as fb
from fmnbench.routing.domains import augment
from fmnbench.routing.r3_lp import _Detours
from fmnbench.routing.r3_plan import edge_connectivity, failure_sets, min_mlu, uniform_demand


def ring(n):
    ang = 2 * np.pi * np.arange(n) / n
    return fb.Graph.from_edges(np.c_[np.cos(ang), np.sin(ang)], [(i, (i + 1) % n)
                                                                  for i in range(n)])


def complete(n):
    ang = 2 * np.pi * np.arange(n) / n
    return fb.Graph.from_edges(np.c_[np.cos(ang), np.sin(ang)],
                               list(itertools.combinations(range(n), 2)))


def grid(rows, cols):
    pts = np.array([(x, y) for y in range(rows) for x in range(cols)], float)
    e = [(y * cols + x, y * cols + x + 1) for y in range(rows) for x in range(cols - 1)]
    e += [(y * cols + x, (y + 1) * cols + x) for y in range(rows - 1) for x in range(cols)]
    return fb.Graph.from_edges(pts, e)


def enumerated_mu(g, d, F, cap):
    """The robust LP with explicit constraints, written with loops (independent of r3's
    vectorised build): for every arc a and every set S of at most F links,
    Σ_t f[t,a] + Σ_{l∈S} cap_l (p[2l,a] + p[2l+1,a]) <= μ cap(a)."""
    n, L = g.n_nodes, g.n_edges
    A = 2 * L
    arcs = []
    for (i, j) in g.edges.tolist():
        arcs += [(i, j), (j, i)]
    dests = [t for t in range(n) if d[:, t].sum() > 0]
    T = len(dests)
    nf, nvar = T * A, T * A + A * A + 1
    mu = nvar - 1

    def fv(t, a):
        return t * A + a

    def pv(b, a):
        return nf + b * A + a

    def node_row(var, v):  # out - in at vertex v of the flow whose arc variables are var(a)
        row = {}
        for a, (u, w) in enumerate(arcs):
            if u == v:
                row[var(a)] = 1.0
            if w == v:
                row[var(a)] = -1.0
        return row

    eq_rows, eq_rhs = [], []
    for ti, t in enumerate(dests):
        for v in range(n):
            if v != t:
                eq_rows.append(node_row(lambda a, ti=ti: fv(ti, a), v))
                eq_rhs.append(d[v, t])
    for b, (s, h) in enumerate(arcs):
        for v in range(n):
            eq_rows.append(node_row(lambda a, b=b: pv(b, a), v))
            eq_rhs.append(1.0 if v == s else -1.0 if v == h else 0.0)
    ub_rows = []
    sets = [s for k in range(F + 1) for s in itertools.combinations(range(L), k)]
    for a in range(A):
        for S in sets:
            row = {fv(ti, a): 1.0 for ti in range(T)}
            for l in S:
                row[pv(2 * l, a)] = row.get(pv(2 * l, a), 0) + cap[l]
                row[pv(2 * l + 1, a)] = row.get(pv(2 * l + 1, a), 0) + cap[l]
            row[mu] = -cap[a // 2]
            ub_rows.append(row)

    def dense(rows):
        M = np.zeros((len(rows), nvar))
        for r, row in enumerate(rows):
            for k, v in row.items():
                M[r, k] = v
        return M

    bounds = [(0, None)] * nvar
    for b in range(A):
        for a in (2 * (b // 2), 2 * (b // 2) + 1):
            bounds[pv(b, a)] = (0, 0)
    c = np.zeros(nvar)
    c[mu] = 1
    res = linprog(c, A_ub=dense(ub_rows), b_ub=np.zeros(len(ub_rows)), A_eq=dense(eq_rows),
                  b_eq=np.array(eq_rhs), bounds=bounds, method="highs")
    assert res.status == 0
    return res.fun


@pytest.mark.parametrize("n", [5, 7, 8])
def test_ring_mu_by_hand(n):
    """Ring C_n, capacity 1, F = 1, every vertex sends ``load`` split evenly (d = load/(n-1)).

    Protection: when link (i, i+1) fails, the unit flow i → i+1 can only go the long way round,
    so it puts 1 on every arc of the other direction but its own link's; hence for every arc a,
    max_l cap_l (p[2l,a] + p[2l+1,a]) = 1 and, with F = 1, F π[a] + Σ_l λ[a,l] >= 1, reached
    with π = 1, λ = 0. So μ = 1 + (the least possible max base load). The base LP is invariant
    under rotations and the reflection, so (convexity) some optimum loads all 2n arcs equally:
    the max equals the mean = total load / 2n, which shortest paths minimise. Per source the
    distances sum to m(m+1) (n = 2m+1) or m² (n = 2m), so μ = 1 + d m(m+1)/2 or 1 + d m²/2."""
    load = 0.3
    g = ring(n)
    d = uniform_demand(n, load)
    m = n // 2
    per_source = m * (m + 1) if n % 2 else m * m
    plan = fb.r3(g, d, F=1)
    assert plan.mu == pytest.approx(1 + (load / (n - 1)) * per_source / 2, abs=1e-7)


@pytest.mark.parametrize("n", [4, 5, 6])
def test_complete_graph_mu_by_hand(n):
    """K_n, capacity 1, F = 1, d = load/(n-1) per pair: μ = d + 1/(n-2).

    Upper bound: direct base routing (load d on every arc) and the protection of (i, j) split
    evenly over the n-2 two-hop paths i→k→j; an arc i→k then carries 1/(n-2) from each link's
    protection and never from both directions of one link, so π = 1/(n-2). Lower bound: for a
    vertex i and each j, the unit flow protecting i→j leaves i on the n-2 other out-arcs, so
    Σ_{a ∈ out(i), a ≠ i→j} π[a] >= 1; summing over j gives Σ_{out(i)} π >= (n-1)/(n-2); and
    Σ_a base(a) >= n(n-1) d (every pair needs a hop). Averaging the arc rows over the n(n-1)
    arcs: μ >= d + 1/(n-2)."""
    load = 0.5
    d = uniform_demand(n, load)
    plan = fb.r3(complete(n), d, F=1)
    assert plan.mu == pytest.approx(load / (n - 1) + 1 / (n - 2), abs=1e-7)


@pytest.mark.parametrize("g, F", [(grid(2, 3), 1), (grid(3, 3), 1), (ring(5), 1),
                                  (complete(5), 2), (complete(5), 3)])
def test_mu_matches_enumerated_robust_lp(g, F):
    rng = np.random.default_rng(4)
    d = rng.uniform(0, 0.2, (g.n_nodes, g.n_nodes))
    np.fill_diagonal(d, 0)
    cap = rng.uniform(0.5, 2.0, g.n_edges)
    plan = fb.r3(g, d, F=F, capacity=cap)
    assert plan.mu == pytest.approx(enumerated_mu(g, d, F, cap), rel=1e-7, abs=1e-9)


def _check_after_failure(plan, g, d, failed_links, cap):
    r = plan.fail([tuple(g.edges[k]) for k in failed_links])
    N = np.zeros((g.n_nodes, 2 * g.n_edges))
    for k, (i, j) in enumerate(g.edges.tolist()):
        N[i, 2 * k], N[j, 2 * k] = 1, -1
        N[j, 2 * k + 1], N[i, 2 * k + 1] = 1, -1
    for ti, t in enumerate(r.destinations):
        net = N @ r.flows[ti]
        want = d[:, t].copy()
        want[t] = -d[:, t].sum()
        np.testing.assert_allclose(net, want, atol=1e-8)
    dead = np.r_[[2 * k for k in failed_links], [2 * k + 1 for k in failed_links]].astype(int)
    assert np.abs(r.flows[:, dead]).max() <= 1e-12
    np.testing.assert_allclose(r.arc_load, r.flows.sum(0))
    acap = np.repeat(cap, 2)
    assert r.mlu == pytest.approx((r.arc_load / acap).max())
    assert r.delivered == pytest.approx(1.0)
    if plan.mu <= 1:
        assert (r.arc_load <= plan.mu * acap + 1e-8).all()
    opt, _ = min_mlu(g, d, cap, failed=[tuple(g.edges[k]) for k in failed_links])
    assert r.mlu >= opt - 1e-8
    return r


@pytest.mark.parametrize("g, F", [(grid(3, 3), 1), (complete(5), 2), (ring(6), 1),
                                  (complete(6), 3)])
def test_every_failure_set_conserves_and_respects_bound(g, F):
    rng = np.random.default_rng(7)
    d = rng.uniform(0, 0.05, (g.n_nodes, g.n_nodes))
    np.fill_diagonal(d, 0)
    cap = rng.uniform(1.0, 2.0, g.n_edges) if g.n_edges > 10 else np.ones(g.n_edges)
    plan = fb.r3(g, d, F=F, capacity=cap)
    sets, sampled = failure_sets(g.n_edges, F, limit=10_000)
    assert not sampled
    for s in sets:
        _check_after_failure(plan, g, d, s, cap)


def test_bridge_refused():
    g = fb.Graph.from_edges(np.random.default_rng(0).uniform(size=(6, 2)),
                            [(0, 1), (1, 2), (2, 0), (2, 3), (3, 4), (4, 5), (5, 3)])
    assert edge_connectivity(g) == 1
    with pytest.raises(ValueError, match=r"λ = 1.*F = 1"):
        fb.r3(g, uniform_demand(6), F=1)
    with pytest.raises(ValueError, match=r"λ = 2.*F = 2"):
        fb.r3(ring(6), uniform_demand(6), F=2)


@pytest.mark.parametrize("kwargs, match", [
    ({"demand": np.ones((4, 4))}, "zero diagonal"),
    ({"demand": np.zeros((4, 4))}, "all zero"),
    ({"demand": -uniform_demand(4)}, ">= 0"),
    ({"demand": np.ones((2, 2))}, r"\(4, 4\)"),
    ({"F": 0}, "integer >= 1"),
    ({"F": 1.5}, "integer >= 1"),
    ({"capacity": 0.0}, "> 0"),
    ({"capacity": [1.0, 2.0]}, "one value per link"),
    ({"capacity": np.nan}, "finite"),
])
def test_bad_input(kwargs, match):
    args = {"demand": uniform_demand(4), "F": 1, "capacity": 1.0, **kwargs}
    with pytest.raises(ValueError, match=match):
        fb.r3(ring(4), args["demand"], F=args["F"], capacity=args["capacity"])


def test_fail_rejects_unknown_or_repeated_links():
    plan = fb.r3(ring(5), uniform_demand(5), F=1)
    with pytest.raises(ValueError, match="not a link"):
        plan.fail([(0, 2)])
    with pytest.raises(ValueError, match="twice"):
        plan.fail([(0, 1), (1, 0)])
    r = plan.fail([(1, 0)])
    assert r.failed == ((0, 1),)


def test_beyond_f_failures_report_lost_traffic():
    plan = fb.r3(ring(5), uniform_demand(5), F=1)
    r = plan.fail([(0, 1), (2, 3)])  # the ring is cut in two: some demand cannot arrive
    assert r.delivered < 1


def test_same_input_same_plan():
    g = grid(3, 3)
    d = uniform_demand(9, 0.2)
    a, b = fb.r3(g, d), fb.r3(g, d)
    assert a.mu == b.mu
    np.testing.assert_array_equal(a.base, b.base)
    np.testing.assert_array_equal(a.protection, b.protection)


def test_no_protection_loses_what_crossed_the_failed_link():
    """On a 5-ring with one demand 0 → 2 routed 0→1→2, failing link (1, 2) loses all of it;
    failing an unused link loses nothing."""
    g = ring(5)
    d = np.zeros((5, 5))
    d[0, 2] = 0.1
    plan = fb.r3(g, d, F=1)
    from fmnbench.routing.r3_plan import delivered_without_protection

    used = [k for k in range(g.n_edges) if plan.base[0, 2 * k] + plan.base[0, 2 * k + 1] > 0]
    unused = [k for k in range(g.n_edges) if k not in used]
    frac_through = {k: plan.base[0, 2 * k:2 * k + 2].sum() / 0.1 for k in used}
    for k in used:
        assert delivered_without_protection(plan, [k]) == pytest.approx(1 - frac_through[k])
    for k in unused:
        assert delivered_without_protection(plan, [k]) == pytest.approx(1.0)


# ---- the reduced forms (symmetric demand) and the detour kernel ---------------------------
def symmetric_demand(n, seed, scale=0.1):
    rng = np.random.default_rng(seed)
    d = rng.uniform(0, scale, (n, n))
    d = d + d.T
    np.fill_diagonal(d, 0)
    return d


def fmn_domain(n, seed, F):
    """The FMN of ``n`` uniform points, augmented to F + 1 edge connectivity."""
    pts = np.random.default_rng(seed).uniform(size=(n, 2))
    g = fb.fmn(pts, leaf_size=4)
    if edge_connectivity(g) < F + 1:
        g, _, _ = augment(g, F + 1)
    return g


@pytest.mark.parametrize("g, F", [(grid(2, 3), 1), (grid(3, 3), 1), (ring(6), 1),
                                  (complete(5), 1), (complete(5), 2), (complete(5), 3)])
def test_symmetric_demand_matches_enumerated_robust_lp(g, F):
    d = symmetric_demand(g.n_nodes, 11)
    cap = np.random.default_rng(12).uniform(0.5, 2.0, g.n_edges)
    plan = fb.r3(g, d, F=F, capacity=cap)
    assert plan.symmetric
    assert plan.mu == pytest.approx(enumerated_mu(g, d, F, cap), rel=1e-7, abs=1e-9)


@pytest.mark.parametrize("n, seed, F", [(12, 0, 1), (16, 1, 1), (20, 2, 1), (12, 3, 2),
                                        (14, 4, 2)])
def test_reduced_equals_verbatim_on_fmn_domains(n, seed, F):
    g = fmn_domain(n, seed, F)
    d = uniform_demand(g.n_nodes, 0.3)
    cap = np.random.default_rng(seed).uniform(0.5, 2.0, g.n_edges)
    fast = fb.r3(g, d, F=F, capacity=cap)
    slow = fb.r3(g, d, F=F, capacity=cap, reduce=False)
    assert fast.symmetric and not slow.symmetric
    assert fast.mu == pytest.approx(slow.mu, rel=1e-7)
    assert fast.n_variables < slow.n_variables * (0.5 if F == 1 else 0.7)


@pytest.mark.parametrize("g, F", [(grid(3, 3), 1), (complete(5), 2), (complete(6), 1)])
def test_reduced_plans_reconfigure_correctly(g, F):
    """Every failure set: conservation, nothing on failed links, <= μ cap when μ <= 1, never
    below the re-solved optimum (the checks of test_r3, on plans of the reduced forms)."""
    d = symmetric_demand(g.n_nodes, 5, 0.02)
    cap = np.random.default_rng(6).uniform(1.0, 2.0, g.n_edges)
    plan = fb.r3(g, d, F=F, capacity=cap)
    assert plan.symmetric and (plan.mu <= 1 or g.n_nodes == 9)  # K5, K6: the bound is checked
    sets, _ = failure_sets(g.n_edges, F, limit=10_000)
    for s in sets:
        _check_after_failure(plan, g, d, s, cap)


def test_cut_plan_protection_is_unit_detours():
    """Each protection flow of the cutting-plane plan is a unit flow around its own link, and
    π is the largest load a single link's detour puts on each link."""
    g = fmn_domain(18, 7, 1)
    cap = np.random.default_rng(8).uniform(0.5, 2.0, g.n_edges)
    plan = fb.r3(g, uniform_demand(g.n_nodes, 0.2), F=1, capacity=cap)
    n, L = g.n_nodes, g.n_edges
    N = np.zeros((n, 2 * L))
    for k, (i, j) in enumerate(g.edges.tolist()):
        N[i, 2 * k], N[j, 2 * k], N[j, 2 * k + 1], N[i, 2 * k + 1] = 1, -1, 1, -1
    P = plan.protection
    for b in range(2 * L):
        want = np.zeros(n)
        want[np.flatnonzero(N[:, b] == 1)] = 1
        want[np.flatnonzero(N[:, b] == -1)] = -1
        np.testing.assert_allclose(N @ P[b], want, atol=1e-9)
        assert P[b, 2 * (b // 2)] == 0 and P[b, 2 * (b // 2) + 1] == 0
    per_link = P[0::2][:, 0::2] + P[0::2][:, 1::2]  # [l, k]: detour of l on link k
    np.testing.assert_allclose(plan.pi[0::2], (per_link * cap[:, None]).max(0), atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(st.integers(6, 14), st.integers(0, 10**6), st.booleans())
def test_detour_max_flows_match_networkx(n, seed, duplicate_caps):
    """Max flow around every link (capped at its target) and the min cut it reports, against
    networkx on random 2-edge-connected graphs; capacities all equal when ``duplicate_caps``."""
    g = fmn_domain(n, seed, 1)
    rng = np.random.default_rng(seed)
    L = g.n_edges
    capacity = np.full(L, 0.3) if duplicate_caps else rng.uniform(0.0, 1.0, L)
    target = rng.uniform(0.2, 3.0, L)
    flow, value, side = _Detours(g.edges, g.n_nodes, target)(capacity)
    for l, (i, j) in enumerate(g.edges.tolist()):
        G = nx.Graph()
        G.add_nodes_from(range(g.n_nodes))
        for k, (u, v) in enumerate(g.edges.tolist()):
            if k != l:
                G.add_edge(u, v, capacity=capacity[k])
        best = nx.maximum_flow_value(G, i, j)
        assert value[l] == pytest.approx(min(best, target[l]), rel=1e-9, abs=1e-12)
        assert abs(flow[l, l]) == 0 and (np.abs(flow[l]) <= capacity * (1 + 1e-12)).all()
        net = np.zeros(g.n_nodes)  # out - in per vertex: value[l] leaves i, arrives at j
        np.add.at(net, g.edges[:, 0], flow[l])
        np.add.at(net, g.edges[:, 1], -flow[l])
        want = np.zeros(g.n_nodes)
        want[i], want[j] = value[l], -value[l]
        np.testing.assert_allclose(net, want, atol=1e-12)
        if value[l] < target[l] * (1 - 1e-9):  # short: side is the source side of a min cut
            S = side[l].astype(bool)
            assert S[i] and not S[j]
            crossing = [k for k, (u, v) in enumerate(g.edges.tolist())
                        if k != l and S[u] != S[v]]
            assert capacity[crossing].sum() == pytest.approx(best, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("F, reduce", [(1, True), (2, True), (1, False), (3, False)])
def test_lp_variables_counts_what_is_solved(F, reduce):
    from fmnbench.routing.r3_lp import lp_variables

    g = complete(5)
    plan = fb.r3(g, uniform_demand(5, 0.2), F=F, reduce=reduce)
    assert plan.n_variables == lp_variables(5, g.n_edges, F, symmetric=reduce)

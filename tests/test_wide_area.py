"""Hierarchical routing over the local domains (fmnbench.routing.hierarchical) and flat routing."""

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fmnbench as fb
from fmnbench.core.graph import Graph
from fmnbench.routing.flat import flat_routing
from fmnbench.routing.hierarchical import cut_loops, wide_area


def _check_route(path, s, t, graph, failed=()):
    down = {(min(i, j), max(i, j)) for i, j in failed}
    links = graph.edge_set()
    assert path[0] == s and path[-1] == t
    assert len(set(path)) == len(path), "route has a loop"
    for a, b in zip(path[:-1], path[1:]):
        e = (min(a, b), max(a, b))
        assert e in links and e not in down


def _random_case(seed, n, k):
    rng = np.random.default_rng(seed)
    pts = rng.random((n, 2))
    r = fb.connectivity_threshold(pts) * (1.0 + rng.random())
    g = fb.rgg(pts, r)
    k = min(k, n)
    label = np.r_[np.arange(k), rng.integers(0, k, n - k)]
    return g, rng.permutation(label), rng


@settings(max_examples=25, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), n=st.integers(4, 30), k=st.integers(1, 5),
       fail=st.booleans(), metric=st.sampled_from(["border", "hops", "centroid"]))
def test_routes_loop_free_and_reach_target(seed, n, k, fail, metric):
    g, label, rng = _random_case(seed, n, k)
    wa = wide_area(g, label, F=1, protect=fail, domain_metric=metric)
    failed = []
    if fail:  # one link per domain and one per domain pair at most
        seen = set()
        for idx in rng.permutation(wa.graph.n_edges):
            i, j = wa.graph.edges[idx]
            key = tuple(sorted((int(wa.label[i]), int(wa.label[j]))))
            if key not in seen:
                seen.add(key)
                failed.append((int(i), int(j)))
    state = wa.state(failed)
    for s in range(n):
        for t in range(n):
            if s == t:
                continue
            path, walked = state.route(s, t)
            if path is None:
                assert fail, "a connected pair without failures must be delivered"
                continue
            _check_route(path, s, t, wa.graph, failed)
            assert walked >= len(path) - 1


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_domain_gives_flat_shortest_paths(seed):
    g, _, _ = _random_case(seed, 25, 1)
    wa = wide_area(g, np.zeros(25, np.int64), F=1, augment_links=False, protect=False)
    state = wa.state()
    ref = dict(nx.all_pairs_shortest_path_length(g.to_networkx()))
    for s in range(25):
        for t in range(25):
            if s != t:
                path, walked = state.route(s, t)
                _check_route(path, s, t, g)
                assert len(path) - 1 == walked == ref[s][t]


def _two_domains():
    """Two 4-cycles (each 2-edge-connected) joined by the single link 1-4."""
    pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [2, 0], [3, 0], [3, 1], [2, 1]], float)
    edges = [(0, 1), (1, 2), (2, 3), (0, 3), (4, 5), (5, 6), (6, 7), (4, 7), (1, 4)]
    return Graph.from_edges(pts, edges), np.array([0, 0, 0, 0, 1, 1, 1, 1])


def test_two_domains_survive_an_inter_domain_failure_only_with_two_links():
    g, label = _two_domains()
    across = [(s, t) for s in range(4) for t in range(4, 8)]
    single = wide_area(g, label, F=1, augment_links=False)
    assert single.short_pairs.tolist() == [[0, 1, 1]]
    cut = single.state([(1, 4)])
    assert all(cut.route(s, t)[0] is None for s, t in across)
    both = wide_area(g, label, F=1)
    assert both.short_pairs.tolist() == [[0, 1, 1]]
    assert both.added_inter.tolist() == [[2, 7]]  # the shortest missing cross pair (d = 1)
    assert both.energy_inter == pytest.approx(1.0)
    for link in ([1, 4], [2, 7]):
        state = both.state([link])
        for s, t in across:
            path, _ = state.route(s, t)
            _check_route(path, s, t, both.graph, [link])


def test_intra_failures_use_r3_detours_and_are_delivered():
    pts = np.random.default_rng(3).random((120, 2))
    g = fb.fmn(pts)
    wa = wide_area(g, fb.local_domains(g, 30), F=1)
    assert all(t.lam >= 2 for t in wa.tables if t.ids.size >= 3)
    rng = np.random.default_rng(0)
    failed = []
    for t in wa.tables:
        if t.graph.n_edges and t.plan is not None:
            failed.append(t.ids[t.graph.edges[rng.integers(t.graph.n_edges)]].tolist())
    assert len(failed) >= 3
    state = wa.state(failed)
    assert state.local_seconds.max() < 0.05
    for s, t in rng.integers(0, 120, (300, 2)):
        if s != t:
            path, walked = state.route(s, t)
            _check_route(path, int(s), int(t), wa.graph, failed)


def test_state_per_robot_bounds():
    pts = np.random.default_rng(4).random((100, 2))
    g = fb.fmn(pts)
    wa = wide_area(g, fb.local_domains(g, 25), F=1)
    sizes = np.array([t.ids.size for t in wa.tables])
    entries = wa.routing_entries()
    assert (entries <= sizes[wa.label] + len(wa)).all()
    assert (entries == sizes[wa.label] - 1 + len(wa) - 1).all()
    assert (wa.protection_entries() >= 0).all()


def test_domain_labels_checked():
    g, _ = _two_domains()
    with pytest.raises(ValueError, match="labels"):
        wide_area(g, np.array([0, 0, 0, 0, 2, 2, 2, 2]))
    with pytest.raises(ValueError, match="integer labels"):
        wide_area(g, np.zeros(3, np.int64))
    with pytest.raises(ValueError, match="domain_metric"):
        wide_area(g, np.zeros(8, np.int64), domain_metric="euclid")
    with pytest.raises(ValueError, match="F must be"):
        wide_area(g, np.zeros(8, np.int64), F=0)
    with pytest.raises(ValueError, match="not a link"):
        wide_area(g, np.zeros(8, np.int64), protect=False).state([(0, 5)])


def test_cut_loops():
    assert cut_loops([0, 1, 2, 1, 3]) == [0, 1, 3]
    assert cut_loops([0, 1, 2, 0, 4, 2, 5]) == [0, 4, 2, 5]
    assert cut_loops([3]) == [3]


def test_flat_routing_against_networkx_after_failures():
    g, _, rng = _random_case(7, 30, 1)
    failed = [tuple(g.edges[i]) for i in rng.choice(g.n_edges, 4, replace=False)]
    flat = flat_routing(g, failed)
    h = g.to_networkx()
    h.remove_edges_from(failed)
    ref = dict(nx.all_pairs_shortest_path_length(h))
    for s in range(30):
        for t in range(30):
            path = flat.route(s, t)
            if t not in ref[s]:
                assert path is None
            else:
                assert len(path) - 1 == ref[s][t]
                _check_route(path, s, t, g, failed)
    assert flat.recompute_seconds >= 0


def test_r3_refuses_a_whole_swarm_fast():
    """The issue's new user: R3 on a whole 1000-robot FMN must refuse at once, naming the fix."""
    import time

    from fmnbench.routing.r3_plan import uniform_demand

    pts = np.random.default_rng(0).random((1000, 2))
    g = fb.restrict(fb.fmn(pts), 0.3)
    d = uniform_demand(1000, 0.2)
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="R3 LP too large.*local_domains.*wide_area") as err:
        fb.r3(g, d, F=1, capacity=1.0)
    assert time.perf_counter() - t0 < 5.0
    assert "\n" not in str(err.value)
    small = Graph.from_edges(np.eye(4, 2), [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)])
    with pytest.raises(ValueError, match="R3 LP too large"):
        fb.r3(small, uniform_demand(4), F=1, max_variables=10)
    assert fb.r3(small, uniform_demand(4), F=1, max_variables=None).mu > 0
    with pytest.raises(ValueError, match="max_variables must be"):
        fb.r3(small, uniform_demand(4), F=1, max_variables=0)


def test_study_evaluation_is_reproducible():
    """Same seed, same routes and metrics (timings aside)."""
    from fmnbench.experiments.wide_area_study import evaluate

    pts = np.random.default_rng(5).random((60, 2))
    g = fb.fmn(pts)
    dom = fb.local_domains(g, 15)
    pairs = np.random.default_rng(1).integers(0, 60, (30, 2))
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    run = {"load": 0.2, "lp_max_variables": 50000}
    a = evaluate(g, dom, 1, pairs, 2, run, np.random.default_rng(7))
    b = evaluate(g, dom, 1, pairs, 2, run, np.random.default_rng(7))
    timed = {"local_s", "local_s_median", "domain_s", "flat_s", "local_all", "info", "inter_s",
             "scratch_s", "single_s", "single_cpu_s"}
    for k in a:
        if k not in timed:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    assert a["h_ok"][np.isfinite(a["f_hops"])].all()


@settings(max_examples=25, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), n=st.integers(4, 30), k=st.integers(2, 6),
       n_fail=st.integers(0, 3))
def test_border_exits_follow_fewest_hops_to_each_domain(seed, n, k, n_fail):
    """With only inter-domain links failed, a robot's cost to domain T is the least
    d(u, y) + m_T(y) over T's border robots y (d: BFS distance in the surviving graph, networkx;
    m_T(y): y's mean hop distance to T's robots inside T), and its route reaches t."""
    g, label, rng = _random_case(seed, n, k)
    wa = wide_area(g, label, F=1, protect=False)
    cross = wa.graph.edges[wa.cross]
    failed = [tuple(map(int, cross[i])) for i in
              rng.permutation(len(cross))[:min(n_fail, len(cross))]]
    state = wa.state(failed)
    G = wa.graph.to_networkx()
    G.remove_edges_from(failed)
    live = [e for e in cross.tolist() if tuple(e) not in set(failed)]
    for T in range(len(wa)):
        members = [int(v) for v in np.flatnonzero(wa.label == T)]
        H = nx.subgraph(G, members)  # only inter-domain links failed: T's tables hold
        border = {v for e in live for v in e if wa.label[v] == T}
        m = {y: np.mean([nx.shortest_path_length(H, y, v) for v in members]) for y in border}
        for u in range(n):
            a = int(wa.label[u])
            if a == T:
                continue
            d = nx.single_source_shortest_path_length(G, u)
            ref = min((d[y] + m[y] for y in border if y in d), default=np.inf)
            assert state.border.cost[a][wa.local[u], T] == pytest.approx(ref, abs=1e-9)
            path, _ = state.route(u, members[-1])
            if path is None:
                assert not np.isfinite(ref)
            else:
                _check_route(path, u, members[-1], wa.graph, failed)


@settings(max_examples=20, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), n=st.integers(4, 30), k=st.integers(1, 5),
       fail=st.booleans(), direct=st.booleans())
def test_batch_routes_are_the_packet_routes(seed, n, k, fail, direct):
    g, label, rng = _random_case(seed, n, k)
    wa = wide_area(g, label, F=1, protect=fail, direct=direct)
    failed = []
    if fail:  # up to two links per domain: R3 protects one, the second may lose packets
        count = {}
        for idx in rng.permutation(wa.graph.n_edges):
            i, j = (int(v) for v in wa.graph.edges[idx])
            key = tuple(sorted((int(wa.label[i]), int(wa.label[j]))))
            if count.get(key, 0) < 2:
                count[key] = count.get(key, 0) + 1
                failed.append((i, j))
    state = wa.state(failed)
    pairs = np.array([(s, t) for s in range(n) for t in range(n) if s != t], np.int64)
    assert state.routes(pairs) == [state.route(int(s), int(t)) for s, t in pairs]

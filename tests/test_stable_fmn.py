import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fmnbench as fb
from fmnbench.core.graph import Kind
from fmnbench.graphs.fmn_rules import DEFAULT_SPLIT_HYSTERESIS, leaf_keys, membership_of
from tests.test_network import adversarial_points


def _step(p, rng, s=0.02):
    return p + 0.01 + rng.normal(0, s, p.shape)


def test_off_by_default_equals_plain():
    rng = np.random.default_rng(3)
    p = rng.uniform(-1, 1, (800, 2))
    g0 = fb.fmn(p)
    q = _step(p, rng)
    plain = fb.fmn(q)
    for g in (fb.fmn(q, previous=None, hysteresis=0.25), fb.fmn(q, previous=g0, hysteresis=0)):
        assert np.array_equal(g.edges, plain.edges) and np.array_equal(g.kinds, plain.kinds)
    # unchanged points and tree: the stable FMN is the plain one
    same = fb.fmn(p, previous=g0, hysteresis=0.25)
    assert np.array_equal(same.edges, g0.edges) and np.array_equal(same.kinds, g0.kinds)
    with pytest.raises(ValueError, match="hysteresis"):
        fb.fmn(q, previous=g0, hysteresis=-1)
    with pytest.raises(ValueError, match="vertices"):
        fb.fmn(q[:-1], previous=g0, hysteresis=0.25)


def _box_of_key(key):
    """(level, ix, iy) of a clique key, by the definition of leaf_keys."""
    level = 0
    while (4 ** (level + 1) - 1) // 3 <= key:
        level += 1
    r = key - (4**level - 1) // 3
    return level, r >> level, r & ((1 << level) - 1)


def _touch(tree, a, b):
    box = []
    for c in (a, b):
        sh = 30 - int(tree.level[c])
        x, y = int(tree.ix[c]), int(tree.iy[c])
        box.append((x << sh, (x + 1) << sh, y << sh, (y + 1) << sh))
    (ax0, ax1, ay0, ay1), (bx0, bx1, by0, by1) = box
    return ax0 <= bx1 and bx0 <= ax1 and ay0 <= by1 and by0 <= ay1


def _oracle_stable(g, g0, h):
    """Rules 1-3 of the stable FMN with grid cliques (``cliques="grid"``) in plain Python:
    (member leaf per vertex, {edge: kind})."""
    tree = g.meta["tree"]
    w = tree.work_vertices.tolist()
    n = len(w)
    leaf_of = tree.leaf_of_vertex().tolist()
    boxes = {(int(tree.level[b]), int(tree.ix[b]), int(tree.iy[b])): int(b) for b in tree.leaves}
    x0, y0 = tree.work_root_center - tree.work_root_side / 2
    s, ox, oy = tree.previous_root or (0, 0, 0)
    member = []
    for u, key in enumerate(membership_of(g0).tolist()):
        lev, bx, by = _box_of_key(key)
        b = None
        if (ox << lev) % 2 == 0 and (oy << lev) % 2 == 0:  # a box of the new grid
            b = boxes.get((lev + s, bx + (ox << lev) // 2, by + (oy << lev) // 2))
        if b is not None:
            side = tree.work_root_side / 2 ** int(tree.level[b])
            lx, ly = x0 + int(tree.ix[b]) * side, y0 + int(tree.iy[b]) * side
            x, y = w[u]
            if (lx - h * side <= x <= lx + side + h * side
                    and ly - h * side <= y <= ly + side + h * side):
                member.append(b)
                continue
        member.append(leaf_of[u])
    groups = {}
    for u, b in enumerate(member):
        groups.setdefault(b, []).append(u)
    edges = {(a, c): Kind.CLIQUE for vs in groups.values() for i, a in enumerate(vs)
             for c in vs[i + 1:]}

    def d2(u, v):
        dx, dy = w[u][0] - w[v][0], w[u][1] - w[v][1]
        return dx * dx + dy * dy

    def length(u, v):
        return float(np.hypot(w[u][0] - w[v][0], w[u][1] - w[v][1]))

    old = [tuple(e) for e, k in zip(g0.edges.tolist(), g0.kinds) if k == Kind.ADJACENT]
    held = sorted(groups)
    for i, a in enumerate(held):
        for b in held[i + 1:]:
            if not _touch(tree, a, b):
                continue
            close = min((d2(u, v), min(u, v), max(u, v)) for u in groups[a]
                         for v in groups[b])[1:]
            kept = [(length(u, v), u, v) for u, v in old
                    if {member[u], member[v]} == {a, b}
                    and length(u, v) <= (1 + h) * length(*close)]
            edges[min(kept)[1:] if kept else close] = Kind.ADJACENT
    linked = {u for e in edges for u in e}
    for u in range(n):
        if u not in linked and n > 1:
            v = min((d2(u, v), min(u, v), max(u, v)) for v in range(n) if v != u)
            edges[v[1:]] = Kind.ISOLATED
    return member, edges


@st.composite
def _motions(draw):
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    n = draw(st.integers(2, 160))
    p = rng.uniform(-1, 1, (n, 2))
    if draw(st.booleans()):  # two clusters: empty regions, isolated vertices, bridges
        p[: n // 2] = p[: n // 2] * 0.1 + 0.6
    steps = [rng.normal(0, draw(st.sampled_from([0.005, 0.02, 0.1])), (n, 2))
             + draw(st.sampled_from([0.0, 0.01, 0.3])) for _ in range(3)]
    return (p, steps, draw(st.sampled_from([1, 3, 5, 10])), draw(st.sampled_from([0.1, 0.25, 0.5])),
            draw(st.integers(0, 3)), draw(st.sampled_from(["bridge", "paper"])))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_motions())
def test_stable_rules_against_oracle(case):
    p, steps, leaf, h, k, connect = case
    g0 = fb.fmn(p, leaf_size=leaf, connect=connect)
    for dp in steps:
        p = p + dp
        g = fb.fmn(p, leaf_size=leaf, previous=g0, hysteresis=h, split_hysteresis=k,
                   connect=connect, cliques="grid")
        member, want = _oracle_stable(g, g0, h)
        tree = g.meta["tree"]
        assert g.meta["membership"].tolist() == leaf_keys(tree.level[member], tree.ix[member],
                                                          tree.iy[member]).tolist()
        got = {tuple(e): Kind(c) for e, c in zip(g.edges.tolist(), g.kinds)}
        bridges = {e for e, c in got.items() if c == Kind.BRIDGE}
        assert {e: c for e, c in got.items() if c != Kind.BRIDGE} == want
        assert np.array_equal(g.edges, np.unique(g.edges, axis=0))  # canonical, sorted
        assert (g.edges[:, 0] < g.edges[:, 1]).all() if g.n_edges else True
        comps = nx.number_connected_components(
            nx.Graph(list(want)) if want else nx.empty_graph(0)) + len(p) - len(
                {u for e in want for u in e})
        assert g.meta["components_paper"] == comps
        if connect == "bridge":
            assert len(bridges) == comps - 1
            assert nx.is_connected(g.to_networkx())
        else:
            assert not bridges
        g0 = g


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(adversarial_points(), st.sampled_from([0.1, 0.25, 0.5]), st.integers(0, 2**31))
def test_stable_fmn_always_connected(case, h, seed):
    pts, extra, leaf = case
    rng = np.random.default_rng(seed)
    g = fb.fmn(pts, leaf_size=leaf, extra_points=extra)
    for _ in range(3):
        pts = pts + rng.normal(0, 0.01 * (np.ptp(pts) + 1e-9), pts.shape)
        g = fb.fmn(pts, leaf_size=leaf, extra_points=extra, previous=g, hysteresis=h)
        assert nx.is_connected(g.to_networkx())
        assert set(np.unique(g.kinds).tolist()) <= {int(k) for k in Kind}


def test_given_tree_and_stable_tree_defaults():
    rng = np.random.default_rng(4)
    p = rng.uniform(-1, 1, (500, 2))
    g0 = fb.fmn(p)
    q = _step(p, rng)
    plain_tree = fb.quadtree(q)
    g = fb.fmn(q, tree=plain_tree, previous=g0, hysteresis=0.25)
    assert g.meta["tree"] is plain_tree  # a given tree is used as it is
    g = fb.fmn(q, previous=g0, hysteresis=0.25)
    assert g.meta["split_hysteresis"] == DEFAULT_SPLIT_HYSTERESIS
    assert g.meta["tree"].previous_root is not None  # the root tracked g0's
    # the stable tree of the default call is stable_quadtree's
    t = fb.tree.stable_quadtree(q, g0.meta["tree"], DEFAULT_SPLIT_HYSTERESIS)
    assert np.array_equal(t.vertex_start, g.meta["tree"].vertex_start)
    assert np.array_equal(t.level, g.meta["tree"].level)


def test_depth_capped_leaves_through_a_root_doubling():
    # coincident robots sit in level-30 leaves; a robot leaving the root doubles it, which
    # would push those boxes below the depth cap: they are no cliques of the new tree
    rng = np.random.default_rng(6)
    p = np.concatenate([np.zeros((6, 2)), rng.uniform(-1, 1, (30, 2))])
    g0 = fb.fmn(p, leaf_size=2)
    assert g0.meta["tree"].depth == 30
    q = p.copy()
    q[np.argmin(q[:, 0])] -= [0.7, 0.0]
    q[6:] += rng.normal(0, 1e-3, (30, 2))
    g = fb.fmn(q, leaf_size=2, previous=g0, hysteresis=0.25, split_hysteresis=1,
               cliques="grid")
    assert g.meta["tree"].previous_root[0] >= 1
    member, want = _oracle_stable(g, g0, 0.25)
    got = {tuple(e): Kind(c) for e, c in zip(g.edges.tolist(), g.kinds) if c != Kind.BRIDGE}
    assert got == want
    assert nx.is_connected(g.to_networkx())

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fmnbench as fb
from fmnbench.graph import Kind
from fmnbench.network import leaf_keys, membership_of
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


def _oracle_members(tree, prev_key, h):
    """Plain-Python sticky membership: the previous key while it is a leaf of ``tree`` and the
    vertex lies in that box grown by h * side, else the vertex's own leaf key."""
    leaf_of = tree.leaf_of_vertex()
    boxes = {int(leaf_keys(tree.level[b], tree.ix[b], tree.iy[b])): b for b in tree.leaves}
    x0, y0 = tree.work_root_center - tree.work_root_side / 2
    out = []
    for u, k in enumerate(prev_key.tolist()):
        b = boxes.get(k)
        if b is not None:
            s = tree.work_root_side / 2 ** int(tree.level[b])
            lx, ly = x0 + int(tree.ix[b]) * s, y0 + int(tree.iy[b]) * s
            x, y = tree.work_vertices[u]
            if lx - h * s <= x <= lx + s + h * s and ly - h * s <= y <= ly + s + h * s:
                out.append(k)
                continue
        b = leaf_of[u]
        out.append(int(leaf_keys(tree.level[b], tree.ix[b], tree.iy[b])))
    return out


@pytest.mark.parametrize("seed", range(5))
def test_sticky_rules_against_oracle(seed):
    rng = np.random.default_rng(seed)
    p = rng.uniform(-1, 1, (int(rng.integers(30, 300)), 2))
    leaf = int(rng.choice([3, 5, 10]))
    h = float(rng.choice([0.1, 0.25, 0.5]))
    g0 = fb.fmn(p, leaf_size=leaf)
    q = _step(p, rng, 0.03)
    g = fb.fmn(q, leaf_size=leaf, previous=g0, hysteresis=h)
    tree = g.meta["tree"]
    member = _oracle_members(tree, membership_of(g0), h)
    assert g.meta["membership"].tolist() == member
    groups = {}
    for u, k in enumerate(member):
        groups.setdefault(k, []).append(u)
    want = {(a, b) for vs in groups.values() for i, a in enumerate(vs) for b in vs[i + 1:]}
    d = {tuple(e): Kind(k) for e, k in zip(g.edges.tolist(), g.kinds)}
    assert {e for e, k in d.items() if k == Kind.CLIQUE} == want
    # one adjacent edge per adjacent leaf pair holding vertices: the closest pair or a previous
    # adjacent edge within (1 + h) of it
    leaf_of = tree.leaf_of_vertex()
    w = tree.work_vertices
    old = {tuple(e) for e, k in zip(g0.edges.tolist(), g0.kinds) if k == Kind.ADJACENT}
    plain = fb.fmn(q, leaf_size=leaf)
    close = {tuple(sorted((leaf_of[a], leaf_of[b]))): (a, b)
             for (a, b), k in zip(plain.edges.tolist(), plain.kinds) if k == Kind.ADJACENT}
    for (a, b), k in d.items():
        if k == Kind.ADJACENT:
            pair = tuple(sorted((leaf_of[a], leaf_of[b])))
            if (a, b) != close[pair]:
                c = close[pair]
                assert (a, b) in old
                assert np.hypot(*(w[a] - w[b])) <= (1 + h) * np.hypot(*(w[c[0]] - w[c[1]]))
    assert nx.is_connected(g.to_networkx())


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

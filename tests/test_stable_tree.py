"""The stable quad-tree (fmnbench.tree.stable_quadtree): tracked root and split hysteresis,
against plain-Python oracles written from the documented rules."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fmnbench as fb
from fmnbench.graphs.fmn_rules import leaf_keys
from fmnbench.tree.build import box_keys, boxes_of_keys, remap_boxes
from fmnbench.tree.stable import ROOT_DOUBLINGS_MAX, ROOT_SLACK_MAX, stable_quadtree

TREE_ARRAYS = ("level", "ix", "iy", "parent", "children", "skip", "vertex_order", "extra_order",
               "vertex_start", "vertex_end", "extra_start", "extra_end", "adjacent_ptr",
               "adjacent_idx", "root_center")


def _same_tree(a, b):
    for name in TREE_ARRAYS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.root_side == b.root_side and a.leaf_size == b.leaf_size


def _oracle_root(prev, verts, allpts):
    """The tracked root by the rules: (corner, side, previous root box) or None (fit afresh).
    A point is inside the root when its cell coordinate ((x - lo) + pad) / side, the key
    formula, lies in [0, 1]."""
    anchor = prev.root_anchor
    d = (verts - prev.vertices).mean(axis=0).tolist()  # the mean displacement as computed
    lo = [anchor[a] + d[a] for a in range(2)]
    pad = [anchor[2 + a] for a in range(2)]
    side = prev.root_side
    pmin = [min(p[a] for p in allpts) for a in range(2)]
    pmax = [max(p[a] for p in allpts) for a in range(2)]
    s, off = 0, [0, 0]
    for doubling in range(ROOT_DOUBLINGS_MAX + 1):
        below = [(pmin[a] - lo[a]) + pad[a] < 0 for a in range(2)]
        above = [((pmax[a] - lo[a]) + pad[a]) / side > 1 for a in range(2)]
        if not any(below + above):
            break
        if doubling == ROOT_DOUBLINGS_MAX:
            return None
        for a in range(2):
            under = -((pmin[a] - lo[a]) + pad[a])
            over = (pmax[a] - lo[a]) + pad[a] - side
            # the old root in the new one, in quarters of the new side: centred unless the
            # points left on one side only, by more than half the old side
            quarter = 1
            if under > side / 2 and over <= side / 2:
                quarter = 2
            elif over > side / 2 and under <= side / 2:
                quarter = 0
            pad[a] += quarter * side / 2
            off[a] += quarter * 2**s
        side *= 2
        s += 1
    if side > ROOT_SLACK_MAX * max(pmax[a] - pmin[a] for a in range(2)):
        return None
    return lo, pad, side, (s, off[0], off[1])


def _cells(pts, lo, pad, side):
    """Level-30 cells of points by the key rule: ceil(t * 2**30) - 1, clamped, with
    t = ((x - lo) + pad) / side (a point on a split line goes to the lower/left box)."""
    n = 2**30
    return [tuple(min(max(math.ceil((((p[a] - lo[a]) + pad[a]) / side) * n) - 1, 0), n - 1)
                  for a in range(2)) for p in pts]


def _oracle_leaves(verts, extra, lo, pad, side, leaf_size, prev, root_box, k):
    """Leaves (level, ix, iy, vertex ids, extra ids) by recursive splitting with the split
    hysteresis thresholds of the previous tree's boxes mapped into this root."""
    kind = {}
    if prev is not None and root_box is not None and k > 0:
        s, nx, ny = root_box
        for b in range(prev.n_boxes):
            lev, bx, by = int(prev.level[b]), int(prev.ix[b]), int(prev.iy[b])
            # the previous corner is (nx, ny) / 2**(s + 1) root sides above this root's
            ox, oy = nx * 2**lev / 2, ny * 2**lev / 2
            if ox == int(ox) and oy == int(oy):
                kind[(lev + s, bx + int(ox), by + int(oy))] = bool(prev.is_leaf[b])
    vc, ec = _cells(verts, lo, pad, side), _cells(extra, lo, pad, side)
    out = []

    def split(level, ix, iy, vids, eids):
        was = kind.get((level, ix, iy))
        limit = leaf_size if was is None else (leaf_size + k if was else max(leaf_size - k, 1))
        if (len(vids) > limit or len(eids) > limit) and level < 30:
            sh = 30 - level - 1
            for q in range(4):
                qx, qy = q & 1, q >> 1

                def inside(c, qx=qx, qy=qy):
                    return (c[0] >> sh) & 1 == qx and (c[1] >> sh) & 1 == qy

                cv = [i for i in vids if inside(vc[i])]
                ce = [i for i in eids if inside(ec[i])]
                if cv or ce:
                    split(level + 1, 2 * ix + qx, 2 * iy + qy, cv, ce)
        else:
            out.append((level, ix, iy, sorted(vids), sorted(eids)))

    split(0, 0, 0, list(range(len(verts))), list(range(len(extra))))
    return sorted(out)


def _leaves(tree):
    return sorted((int(tree.level[b]), int(tree.ix[b]), int(tree.iy[b]),
                   sorted(tree.box_vertices(b).tolist()),
                   sorted(tree.box_extra_points(b).tolist())) for b in tree.leaves)


def test_no_previous_or_still_points_give_the_plain_tree():
    rng = np.random.default_rng(5)
    p = rng.uniform(-1, 1, (700, 2))
    extra = rng.uniform(-1.5, 1, (90, 2))
    plain = fb.quadtree(p, extra_points=extra)
    for k in (0, 3):
        _same_tree(stable_quadtree(p, None, k, extra_points=extra), plain)
        # unchanged points: the root does not move; leaves hold <= leaf_size, split boxes more
        same = stable_quadtree(p, plain, k, extra_points=extra)
        assert same.previous_root == (0, 0, 0)
        _same_tree(same, plain)
    assert plain.previous_root is None


def test_k0_unchanged_root_is_the_plain_tree_of_that_root():
    # k = 0 with the root kept (all points stay inside): FMMLIB2D's splitting in that root
    rng = np.random.default_rng(8)
    p = rng.uniform(-1, 1, (400, 2))
    prev = fb.quadtree(p, leaf_size=5)
    q = 0.97 * p + rng.normal(0, 0.005, p.shape)  # shrink a little: nothing leaves the root
    t = stable_quadtree(q, prev, 0, leaf_size=5)
    assert t.root_side == prev.root_side and t.previous_root == (0, 0, 0)
    a = t.root_anchor.tolist()
    want = _oracle_leaves(q.tolist(), [], a[:2], a[2:], t.root_side, 5, prev, (0, 0, 0), 0)
    assert _leaves(t) == want


@st.composite
def motion(draw):
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    n = draw(st.integers(2, 90))
    p = rng.uniform(-1, 1, (n, 2)) * [1, draw(st.sampled_from([1.0, 0.3]))]
    extra = rng.uniform(-1.2, 1.2, (draw(st.integers(0, 30)), 2))
    steps = []
    for _ in range(3):
        scale = draw(st.sampled_from([0.0, 0.01, 0.05, 0.3]))
        drift = draw(st.sampled_from([0.0, 0.02, -0.4]))
        steps.append(rng.normal(0, scale, (n, 2)) + drift)
    return p, extra, steps, draw(st.sampled_from([1, 2, 3, 5])), draw(st.integers(0, 4))


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(motion())
def test_stable_tree_against_oracle(case):
    p, extra, steps, leaf, k = case
    tree = stable_quadtree(p, None, k, leaf_size=leaf, extra_points=extra)
    for dp in steps:
        q = p + dp
        t = stable_quadtree(q, tree, k, leaf_size=leaf, extra_points=extra)
        assert t.frame.is_identity
        allpts = q.tolist() + extra.tolist()
        root = _oracle_root(tree, q, allpts)
        if root is None:
            assert t.previous_root is None
            _same_tree(t, fb.quadtree(q, leaf_size=leaf, extra_points=extra))
        else:
            lo, pad, side, box = root
            assert t.previous_root == box
            assert t.root_side == side
            assert np.allclose(t.root_anchor, lo + pad, rtol=0, atol=1e-12)
            want = _oracle_leaves(q.tolist(), extra.tolist(), lo, pad, side, leaf, tree, box, k)
            assert _leaves(t) == want
        # every point lies in its leaf (closed box, rounding aside)
        for b in t.leaves:
            c, s = t.center[b], t.side[b]
            v = q[t.box_vertices(b)]
            assert (np.abs(v - c) <= s / 2 * (1 + 1e-9) + 1e-12).all()
        tree, p = t, q


def test_doubling_keeps_old_boxes():
    rng = np.random.default_rng(2)
    p = rng.uniform(-1, 1, (300, 2))
    prev = fb.quadtree(p, leaf_size=4)
    q = p.copy()
    q[np.argmin(q[:, 0])] -= [0.5, 0.0]  # one robot leaves on the left, one near the
    q[np.argmin(np.abs(q[:, 0]))] += [0.5, 0.0]  # centre moves right: no mean displacement
    t = stable_quadtree(q, prev, 0, leaf_size=4)
    assert t.previous_root == (1, 1, 1) and t.root_side == 2 * prev.root_side  # centred
    d = (q - p).mean(axis=0)
    assert np.abs(d).max() < 1e-15
    assert np.allclose(t.root_center, prev.root_center, atol=1e-12)
    # each old box below the root is, as a box of the new grid, the same square
    lev, bx, by, valid = remap_boxes(prev.level, prev.ix, prev.iy, t.previous_root)
    assert valid.tolist() == (prev.level > 0).tolist()
    side = t.root_side / 2.0**lev
    lo = t.root_center - t.root_side / 2
    centre = np.stack([lo[0] + (bx + 0.5) * side, lo[1] + (by + 0.5) * side], axis=1)
    assert np.allclose(centre[valid], prev.center[valid], atol=1e-12)
    assert np.allclose(side, prev.side)
    # a robot far out on one side: the old root goes to the other end
    q = p.copy()
    far = np.argmin(q[:, 0])
    back = np.argsort(np.abs(q[:, 0] + 0.8))[:2]
    back = back[back != far][0]
    q[far] -= [1.5, 0.0]
    q[back] += [1.5, 0.0]  # no mean displacement, and inside
    t = stable_quadtree(q, prev, 0, leaf_size=4)
    assert t.previous_root == (1, 2, 1)  # at the top along x, centred along y
    lev, bx, by, valid = remap_boxes(prev.level, prev.ix, prev.iy, t.previous_root)
    assert valid.tolist() == (prev.level > 0).tolist()
    lo = t.root_center - t.root_side / 2
    centre = np.stack([lo[0] + (bx + 0.5) * side, lo[1] + (by + 0.5) * side], axis=1)
    assert np.allclose(centre[valid], prev.center[valid], atol=1e-12)


def test_box_keys_round_trip():
    rng = np.random.default_rng(0)
    lev = rng.integers(0, 31, 2000)
    ix = (rng.random(2000) * 2.0**lev).astype(np.int64)
    iy = (rng.random(2000) * 2.0**lev).astype(np.int64)
    keys = box_keys(lev, ix, iy)
    assert np.array_equal(keys, leaf_keys(lev, ix, iy))
    assert len(np.unique(keys)) == len(np.unique(np.stack([lev, ix, iy], 1), axis=0))
    back = boxes_of_keys(keys)
    for a, b in zip(back, (lev, ix, iy)):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("k", [-1, 1.5, True, "2", None])
def test_bad_split_hysteresis(k):
    p = np.random.default_rng(1).uniform(-1, 1, (50, 2))
    g = fb.fmn(p)
    with pytest.raises(ValueError, match="split_hysteresis"):
        fb.fmn(p, previous=g, hysteresis=0.25, split_hysteresis=k)
    with pytest.raises(ValueError, match="split_hysteresis"):
        stable_quadtree(p, g.meta["tree"], k)


def test_previous_tree_must_match():
    p = np.random.default_rng(1).uniform(-1, 1, (50, 2))
    with pytest.raises(ValueError, match="vertices"):
        stable_quadtree(p[:-1], fb.quadtree(p), 2)
    with pytest.raises(ValueError, match="QuadTree"):
        stable_quadtree(p, "tree", 2)

"""The incremental rebuild of the stable tree (fmnbench.tree.incremental): on the previous
grid it must give the full build's tree array for array (hence the same FMN), over motions
of every kind; elsewhere stable_quadtree must fall back to the full build."""

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import fmnbench as fb
import fmnbench.tree.incremental as inc_mod
import fmnbench.tree.stable as tree_mod
from fmnbench.tree.stable import stable_quadtree

ARRAYS = ("level", "ix", "iy", "parent", "children", "skip", "vertex_order", "extra_order",
          "vertex_start", "vertex_end", "extra_start", "extra_end", "adjacent_ptr",
          "adjacent_idx", "root_center", "root_anchor", "work_root_center")


def _identical(a, b):
    for name in ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert np.array_equal(x, y), name
    assert a.root_side == b.root_side and a.work_root_side == b.work_root_side
    assert a.leaf_size == b.leaf_size and a.previous_root == b.previous_root


def _both(q, prev, k, leaf, extra):
    """(incremental, full) trees of ``q`` from ``prev``, checked identical; and whether the
    incremental path ran."""
    calls = []
    real = inc_mod.rebuild

    def spy(*a, **kw):
        calls.append(1)
        return real(*a, **kw)

    inc_mod.rebuild = spy
    try:
        t = stable_quadtree(q, prev, k, leaf_size=leaf, extra_points=extra)
    finally:
        inc_mod.rebuild = real
    full = stable_quadtree(q, prev, k, leaf_size=leaf, extra_points=extra, incremental=False)
    _identical(t, full)
    assert bool(calls) == (t.previous_root == (0, 0, 0))
    return t, bool(calls)


def _step(rng, p, kind, scale):
    n = len(p)
    if kind == "drift":  # common drift plus noise
        return p + scale * np.array([0.3, -0.2]) + rng.normal(0, scale, p.shape)
    if kind == "shrink":  # contract a little: nothing leaves the root
        return 0.97 * p + rng.normal(0, scale / 4, p.shape)
    if kind == "cluster":  # a clump gathers around one robot
        c = p[rng.integers(n)]
        near = rng.random(n) < 0.3
        q = p.copy()
        q[near] = c + 0.2 * (p[near] - c)
        return q
    if kind == "leave":  # one robot far out: the root doubles (or is fitted afresh)
        q = p.copy()
        q[rng.integers(n)] += rng.choice([-1.0, 1.0], 2) * rng.uniform(0.5, 3.0)
        return q
    if kind == "duplicate":  # robots onto others' exact positions
        q = p.copy()
        src = rng.integers(n, size=max(1, n // 3))
        q[rng.integers(n, size=len(src))] = p[src]
        return q
    if kind == "collinear":  # onto a line (and back out by the next step's noise)
        q = p.copy()
        q[:, 1] = 0.25 * q[:, 0] + 0.1
        return q
    if kind == "coincide":  # many robots on one point: a depth-capped leaf
        q = p.copy()
        q[: max(1, (2 * n) // 3)] = p[0]
        return q
    if kind == "still":
        return p.copy()
    raise AssertionError(kind)


KINDS = ("drift", "shrink", "cluster", "leave", "duplicate", "collinear", "coincide", "still")


@st.composite
def motions(draw):
    seed = draw(st.integers(0, 2**31))
    n = draw(st.integers(1, 120))
    n_extra = draw(st.sampled_from([0, 0, 3, 25]))
    leaf = draw(st.sampled_from([1, 2, 3, 5, 10]))
    k = draw(st.integers(0, 4))
    steps = draw(st.lists(st.tuples(st.sampled_from(KINDS),
                                    st.sampled_from([0.0, 0.002, 0.02, 0.1])),
                          min_size=2, max_size=6))
    return seed, n, n_extra, leaf, k, steps


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(motions())
def test_incremental_equals_full_build(case):
    seed, n, n_extra, leaf, k, steps = case
    rng = np.random.default_rng(seed)
    p = rng.uniform(-1, 1, (n, 2))
    extra = rng.uniform(-1.1, 1.1, (n_extra, 2))
    prev = stable_quadtree(p, None, k, leaf_size=leaf, extra_points=extra)
    for kind, scale in steps:
        p = _step(rng, p, kind, scale)
        prev, used = _both(p, prev, k, leaf, extra)
        event("incremental" if used else "full build")


@pytest.mark.parametrize("k", [0, 2])
@pytest.mark.parametrize("kind", KINDS)
def test_incremental_path_runs_and_equals_full_build(kind, k):
    # wide extra points hold the root still, so most steps stay on the previous grid
    rng = np.random.default_rng(len(kind) + 10 * k)
    p = rng.uniform(-0.5, 0.5, (1500, 2))
    extra = np.array([[-1.0, -1.0], [1.0, 1.0], [-1.0, 1.0], [1.0, -1.0]])
    prev = stable_quadtree(p, None, k, leaf_size=5, extra_points=extra)
    ran = 0
    for scale in (0.002, 0.01, 0.03, 0.002):
        p = np.clip(_step(rng, p, kind, scale), -0.9, 0.9)
        prev, used = _both(p, prev, k, 5, extra)
        ran += used
    assert ran >= 3


def test_same_edges_as_the_full_build():
    rng = np.random.default_rng(4)
    p = rng.uniform(-1, 1, (3000, 2))
    g_inc = g_full = fb.fmn(p)
    for _ in range(4):
        p = np.clip(0.99 * p + rng.normal(0, 0.01, p.shape), -0.98, 0.98)
        t_inc = stable_quadtree(p, g_inc.meta["tree"], 2)
        t_full = stable_quadtree(p, g_full.meta["tree"], 2, incremental=False)
        assert t_inc.previous_root == (0, 0, 0)
        _identical(t_inc, t_full)
        assert np.array_equal(fb.fmn(p, tree=t_inc).edges, fb.fmn(p, tree=t_full).edges)
        g_inc = fb.fmn(p, tree=t_inc, previous=g_inc, hysteresis=0.25)
        g_full = fb.fmn(p, tree=t_full, previous=g_full, hysteresis=0.25)
        assert np.array_equal(g_inc.edges, g_full.edges)
        assert np.array_equal(g_inc.kinds, g_full.kinds)
        # and the stable FMN's own tree (built inside fmn) is the incremental one
        _identical(fb.fmn(p, previous=g_inc, hysteresis=0.25).meta["tree"],
                   stable_quadtree(p, g_inc.meta["tree"], 2, incremental=False))


def test_depth_capped_points_stay_and_part():
    rng = np.random.default_rng(1)
    p = rng.uniform(-0.8, 0.8, (60, 2))
    p[:25] = [0.3, 0.3]  # 25 coincident robots: a leaf at level 30
    p[-2:] = [[-1.0, -1.0], [1.0, 1.0]]  # the root's corners, moving in by 0.1 at once,
    prev = fb.quadtree(p, leaf_size=4)  # so that the root keeps a margin
    assert prev.depth == tree_mod.MAX_LEVEL
    p[-2:] = [[-0.9, -0.9], [0.9, 0.9]]
    for step in range(4):
        q = p.copy()
        if step >= 2:  # they part
            q[:25] += rng.normal(0, 1e-3, (25, 2))
        prev, used = _both(q, prev, 2, 4, None)
        assert used


def test_empty_and_tiny_inputs():
    extra = np.array([[0.0, 0.0], [1.0, 1.0], [0.5, 0.25]])
    for n in (0, 1, 2):
        p = np.full((n, 2), 0.5)
        prev = stable_quadtree(p, None, 2, leaf_size=1, extra_points=extra)
        for _ in range(2):
            prev, used = _both(p, prev, 2, 1, extra)
            assert used
    # no points at all: the root is fitted, no incremental path
    t = stable_quadtree(np.zeros((0, 2)), fb.quadtree(np.zeros((0, 2))), 2)
    assert t.previous_root is None and t.n_boxes == 1


def test_falls_back_when_the_grid_changed(monkeypatch):
    rng = np.random.default_rng(2)
    p = rng.uniform(-1, 1, (400, 2))
    prev = fb.quadtree(p, leaf_size=4)

    def refuse(*a, **kw):
        raise AssertionError("the incremental path ran on another grid")

    monkeypatch.setattr(inc_mod, "rebuild", refuse)
    q = p.copy()
    q[0] = [-1.6, 0.0]  # leaves the root: it doubles, previous_root (1, ., .)
    t = stable_quadtree(q, prev, 2, leaf_size=4)
    assert t.previous_root not in (None, (0, 0, 0))
    _identical(t, stable_quadtree(q, prev, 2, leaf_size=4, incremental=False))
    q = p * 0.1  # shrinks far inside the root: fitted afresh
    t = stable_quadtree(q, prev, 2, leaf_size=4)
    assert t.previous_root is None
    _identical(t, fb.quadtree(q, leaf_size=4))
    with pytest.raises(AssertionError, match="another grid"):
        stable_quadtree(p, prev, 2, leaf_size=4)  # the same grid: the incremental path


def test_motion_results_unchanged(monkeypatch):
    from fmnbench.motion.scenario import load_scenario, scenario_robots
    from fmnbench.motion.simulation import MotionParams, Simulation

    sc = load_scenario()
    params = MotionParams(hysteresis=0.25, robots_repel=True)

    def run():
        sim = Simulation(sc, scenario_robots(sc, 3, 400), params)
        out = []
        for _ in range(8):
            r = sim.evaluate()
            out.append((r.positions, r.force, r.graph.edges, r.graph.meta["tree"]))
            sim.advance(r.force)
        return out

    calls = []
    real = inc_mod.rebuild
    monkeypatch.setattr(inc_mod, "rebuild", lambda *a, **kw: calls.append(1) or real(*a, **kw))
    fast = run()
    assert len(calls) >= 3
    full = tree_mod.stable_quadtree
    monkeypatch.setattr(tree_mod, "stable_quadtree",
                        lambda *a, **kw: full(*a, **{**kw, "incremental": False}))
    calls.clear()
    slow = run()
    assert not calls
    for (x, f, e, t), (x2, f2, e2, t2) in zip(fast, slow):
        assert np.array_equal(x, x2) and np.array_equal(f, f2) and np.array_equal(e, e2)
        _identical(t, t2)

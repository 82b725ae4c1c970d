"""FMM (fmnbench.multipole): accuracy against the direct oracle, list completeness, errors."""



import numpy as np
import pytest

from fmnbench.multipole import driver as F
from fmnbench.tree.build import quadtree

EPS = (0.5e-3, 0.5e-6, 0.5e-9)


def _rel(a, b):
    return np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300)


def _uniform(rng, n):
    return rng.uniform(-1, 1, (n, 2))


def _clusters(rng, n):
    # tight Gaussian clusters at several scales (sigma down to 1e-4), nested in one another
    centres = rng.uniform(-1, 1, (4, 2))
    k = rng.integers(0, 4, n)
    sigma = 10.0 ** -rng.integers(1, 5, n)
    pts = centres[k] + rng.normal(size=(n, 2)) * sigma[:, None]
    pts[: n // 10] = centres[0] + rng.normal(size=(n // 10, 2)) * 1e-4
    return pts


def _circle(rng, n):
    t = rng.uniform(0, 2 * np.pi, n)
    return np.c_[np.cos(t), np.sin(t)]


@pytest.mark.parametrize("dist", ["uniform", "clusters", "circle"])
@pytest.mark.parametrize("eps", EPS)
def test_accuracy_self(dist, eps):
    rng = np.random.default_rng(7)
    n = 4000
    x = {"uniform": _uniform, "clusters": _clusters, "circle": _circle}[dist](rng, n)
    q = rng.normal(size=n)  # mixed-sign charges
    res = F.fmm(x, q, eps=eps)
    pd, gd = F.direct(x, q)
    assert _rel(res.potential, pd) < eps
    assert _rel(res.gradient, gd) < eps
    assert res.p == F.nterms(eps)


@pytest.mark.parametrize("eps", EPS)
def test_accuracy_separate_targets(eps):
    rng = np.random.default_rng(8)
    x = _clusters(rng, 3000)
    q = rng.uniform(0, 1, 3000)  # positive charges
    y = rng.uniform(-3, 3, (2000, 2))  # many targets outside the sources' bounding box
    y[:300] = x[:300]  # targets on sources: the zero-distance pair is skipped
    y[300:400] = x[400:500] + 1e-7
    res = F.fmm(x, q, targets=y, eps=eps, return_tree=True)
    pd, gd = F.direct(x, q, y)
    assert _rel(res.potential, pd) < eps
    assert _rel(res.gradient, gd) < eps
    # the same tree serves the targets as vertices (the FMN of the robots)
    assert np.array_equal(res.tree.vertices, y) and np.array_equal(res.tree.extra_points, x)
    again = F.fmm(x, q, targets=y, eps=eps, tree=res.tree)
    assert np.array_equal(again.potential, res.potential)


def test_nterms_rule():
    assert F.nterms(0.5e-6) == 19
    for eps in (0.5e-3, 0.5e-6, 0.5e-9, 1e-12):
        p = F.nterms(eps)
        def r(p):
            return (np.sqrt(2) / 2) ** p / 1.5 ** (p + 1)

        assert r(p) < eps and (p == 2 or r(p - 1) >= eps)


def _reached_sources(plan):
    """Source indices (sorted order) reached by each sorted target through lists 1-4."""
    ss, se = plan.sstart, plan.send

    def rng_of(c):
        return np.arange(ss[c], se[c])

    pos_box = {int(b): t for t, b in enumerate(plan.trg_boxes)}
    out = {}
    for t, b in enumerate(plan.trg_leaves):
        b = int(b)
        boxes = [b] + list(plan.adj_idx[plan.adj_ptr[b]:plan.adj_ptr[b + 1]])  # list 1
        boxes += list(plan.idx3[plan.ptr3[t]:plan.ptr3[t + 1]])  # list 3 of the leaf
        a = b
        while a >= 0:  # lists 2 and 4 of the leaf and its ancestors (through L2L)
            if a in pos_box:
                u = pos_box[a]
                boxes += list(plan.idx2[plan.ptr2[u]:plan.ptr2[u + 1]])
                boxes += list(plan.idx4[plan.ptr4[u]:plan.ptr4[u + 1]])
            a = int(plan.parent[a])
        src = np.concatenate([rng_of(c) for c in boxes])
        out[b] = src
    return out


@pytest.mark.parametrize("case", ["self", "separate", "coincident"])
def test_every_pair_counted_exactly_once(case):
    rng = np.random.default_rng(3)
    x = _clusters(rng, 2500)
    q = np.ones(len(x))
    targets = None
    if case == "separate":
        targets = np.concatenate([rng.uniform(-2, 2, (800, 2)), _clusters(rng, 800)])
    if case == "coincident":
        x[100:200] = x[0]  # one heavily duplicated point (depth-capped leaf)
    plan = F.plan(x, q, targets=targets, eps=0.5e-3, leaf_size=5)
    lists = plan.list_sizes()
    assert lists["list2"] > 0 and lists["list3"] > 0 and lists["list4"] > 0
    reached = _reached_sources(plan)
    ns = len(plan.spts)
    assert set(reached) == set(int(b) for b in plan.trg_leaves)
    for b, src in reached.items():
        counts = np.bincount(src, minlength=ns)
        assert counts.max() == 1 and counts.min() == 1, f"leaf {b}: pairs missed or repeated"


def test_direct_rows_complete_the_expansions_exactly_once():
    # the P2P rows (the leaf, list 1, list 3 boxes of <= p sources, list 4 of leaves of <= p
    # targets) and what M2P, P2L, M2L and L2L still carry reach every source once per target
    rng = np.random.default_rng(4)
    x = np.concatenate([_clusters(rng, 2000), rng.uniform(-1, 1, (300, 2))])
    targets = np.concatenate([rng.uniform(-2, 2, (500, 2)), _clusters(rng, 500)])
    for y in (None, targets):
        plan = F.plan(x, np.ones(len(x)), targets=y, eps=0.5e-2, leaf_size=4)
        p, ss, se = plan.p, plan.sstart, plan.send
        assert plan.ptr_direct[-1] > len(plan.trg_leaves)  # lists 3 and 4 gave some
        pos_box = {int(b): t for t, b in enumerate(plan.trg_boxes)}
        ns = len(plan.spts)
        for t, b in enumerate(plan.trg_leaves):
            b = int(b)
            row = plan.idx_direct[plan.ptr_direct[t]:plan.ptr_direct[t + 1]]
            boxes = list(row)
            boxes += [c for c in plan.idx3[plan.ptr3[t]:plan.ptr3[t + 1]] if se[c] - ss[c] > p]
            a = b
            while a >= 0:
                if a in pos_box:
                    u = pos_box[a]
                    boxes += list(plan.idx2[plan.ptr2[u]:plan.ptr2[u + 1]])
                    if not (a == b and plan.ntrg[b] <= p):
                        boxes += list(plan.idx4[plan.ptr4[u]:plan.ptr4[u + 1]])
                a = int(plan.parent[a])
            src = np.concatenate([np.arange(ss[c], se[c]) for c in boxes])
            counts = np.bincount(src, minlength=ns)
            assert counts.max() == 1 and counts.min() == 1, f"leaf {b}"


def test_monopole_far_field():
    # all charge in one tiny cluster, targets far away: potential -> Q log r exactly in the limit
    rng = np.random.default_rng(5)
    x = rng.normal(size=(500, 2)) * 1e-9
    q = rng.uniform(0.5, 1.5, 500)
    y = np.array([[10.0, 0.0], [0.0, -30.0]])
    res = F.fmm(x, q, targets=y)
    np.testing.assert_allclose(res.potential, q.sum() * np.log(np.hypot(*y.T)), rtol=1e-12)


def test_small_and_empty():
    for n in (0, 1):
        x = np.zeros((n, 2))
        res = F.fmm(x, np.ones(n))
        assert res.potential.shape == (n,) and res.gradient.shape == (n, 2)
        assert not res.potential.any() and not res.gradient.any()
    x = np.array([[0.0, 0.0], [3.0, 4.0]])
    res = F.fmm(x, [2.0, 1.0])
    np.testing.assert_allclose(res.potential, [np.log(5.0), 2 * np.log(5.0)])
    np.testing.assert_allclose(res.gradient, [[-0.12, -0.16], [0.24, 0.32]])
    res = F.fmm(np.zeros((0, 2)), [], targets=[[1.0, 2.0]])
    assert res.potential.tolist() == [0.0]
    res = F.fmm(x, [1.0, 1.0], targets=np.zeros((0, 2)))
    assert res.potential.shape == (0,)
    # coincident points contribute nothing to each other
    res = F.fmm(np.zeros((5, 2)), np.ones(5))
    assert not res.potential.any()


def test_timings_and_grad_flag():
    rng = np.random.default_rng(1)
    x = _uniform(rng, 3000)
    res = F.fmm(x, rng.normal(size=3000), grad=False, return_timings=True)
    assert res.gradient is None and res.tree is None
    for k in ("tree", "lists", "p2m", "m2m", "m2l", "p2l", "l2l", "l2p", "m2p", "p2p", "total"):
        assert res.timings[k] >= 0
    pd, gd = F.direct(x, np.ones(3000), grad=False)
    assert gd is None and pd.shape == (3000,)


def test_prebuilt_tree_self_and_mismatch():
    rng = np.random.default_rng(2)
    x = _uniform(rng, 1000)
    q = rng.normal(size=1000)
    tree = quadtree(x, eps=0.5e-6)  # FMMLIB2D's leaf size (15), the FMN's tree
    a = F.fmm(x, q, tree=tree)
    b = F.fmm(x, q, leaf_size=tree.leaf_size)
    np.testing.assert_allclose(a.potential, b.potential, rtol=1e-13)
    # by default the FMM builds its own tree with its own leaf size: same sums to eps
    c = F.fmm(x, q, return_tree=True)
    assert c.tree.leaf_size == F.fmm_leaf_size(c.p) == 32 != tree.leaf_size
    pd, _ = F.direct(x, q)
    assert _rel(c.potential, pd) < 0.5e-6 and _rel(a.potential, pd) < 0.5e-6
    with pytest.raises(ValueError, match="tree"):
        F.fmm(x[:-1], q[:-1], tree=tree)
    with pytest.raises(ValueError, match="tree"):
        F.fmm(x, q, targets=x + 1, tree=tree)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(sources=[[0.0, np.nan]], charges=[1.0]), "NaN"),
        (dict(sources=np.zeros((3, 2)), charges=np.ones(2)), "shape"),
        (dict(sources=np.zeros((3, 3)), charges=np.ones(3)), "shape"),
        (dict(sources=np.zeros((2, 2)), charges=[1.0, np.inf]), "NaN or infinite"),
        (dict(sources=np.zeros((2, 2)), charges=np.ones(2), targets=[[np.inf, 0]]), "infinite"),
        (dict(sources=np.zeros((2, 2)), charges=np.ones(2), eps=0.0), "eps"),
        (dict(sources=np.zeros((2, 2)), charges=np.ones(2), eps=1.0), "eps"),
        (dict(sources=np.zeros((2, 2)), charges=np.ones(2), eps=-1e-3), "eps"),
        (dict(sources=np.zeros((2, 2)), charges=np.ones(2), leaf_size=0), "leaf_size"),
    ],
)
def test_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        F.fmm(**kwargs)


def test_direct_bad_input():
    with pytest.raises(ValueError, match="shape"):
        F.direct(np.zeros((3, 2)), np.ones(4))


def test_agrees_with_pyfmmlib():
    pyfmmlib = pytest.importorskip("pyfmmlib")
    rng = np.random.default_rng(4)
    n = 5000
    x = _clusters(rng, n)
    q = rng.normal(size=n)
    y = rng.uniform(-1.5, 1.5, (1000, 2))
    src = np.asfortranarray(x.T)
    zeros = np.zeros(n, complex)
    out = pyfmmlib.lfmm2dparttarg(
        2, src, 1, q.astype(complex), 0, zeros, np.zeros((2, n)), 1, 1, 0, len(y),
        np.asfortranarray(y.T), 1, np.zeros(len(y), complex), 1, np.zeros((2, len(y)), complex),
        0, np.zeros((3, len(y)), complex))
    assert out[0] == 0
    res = F.fmm(x, q, eps=0.5e-6)
    rest = F.fmm(x, q, targets=y, eps=0.5e-6)
    # pyfmmlib's "fld" is the gradient of sum q log|x - y| for real charges
    assert _rel(out[1].real, res.potential) < 1e-6
    assert _rel(out[2].T.real, res.gradient) < 1e-6
    assert _rel(out[4].real, rest.potential) < 1e-6
    assert _rel(out[5].T.real, rest.gradient) < 1e-6


@pytest.mark.parametrize("targets", [False, True])
def test_unrolled_m2l_matches_loop_kernel(monkeypatch, targets):
    # the unrolled M2L/M2M/L2L kernels (p <= UNROLL_MAX_P) and the loop kernels used beyond it
    rng = np.random.default_rng(6)
    x = _clusters(rng, 3000)
    q = rng.normal(size=len(x))
    y = rng.uniform(-1.5, 1.5, (1500, 2)) if targets else None
    fast = F.fmm(x, q, targets=y, eps=0.5e-6)
    monkeypatch.setattr(F, "UNROLL_MAX_P", 0)
    loop = F.fmm(x, q, targets=y, eps=0.5e-6)
    # same sums in another order: rounding only
    assert _rel(fast.potential, loop.potential) < 1e-11
    assert _rel(fast.gradient, loop.gradient) < 1e-11


def test_colleagues_are_same_level_touching_boxes():
    rng = np.random.default_rng(9)
    x = _clusters(rng, 3000)
    plan = F.plan(x, np.ones(len(x)), eps=0.5e-3, leaf_size=3)
    lev, ix, iy = plan.level, plan.ix, plan.iy
    for b in range(plan.B):
        same = np.flatnonzero((lev == lev[b]) & (np.abs(ix - ix[b]) <= 1)
                              & (np.abs(iy - iy[b]) <= 1))
        row = plan.col[b]
        assert sorted(row[row >= 0]) == sorted(same)
        for s in np.flatnonzero(row >= 0):
            c = row[s]
            assert (ix[c] - ix[b], iy[c] - iy[b]) == (s // 3 - 1, s % 3 - 1)


def test_vectorisable_log():
    import taichi as ti

    from fmnbench.core import runtime
    from fmnbench.kernels import fmm_ops

    runtime.ensure_init()

    @ti.kernel
    def log_of(x: ti.types.ndarray(dtype=ti.f64, ndim=1), out: ti.types.ndarray(dtype=ti.f64,
                                                                                  ndim=1)):
        for i in range(x.shape[0]):
            out[i] = fmm_ops._log(x[i])

    rng = np.random.default_rng(10)
    x = np.concatenate([np.exp(rng.uniform(-708, 709, 200_000)), 2.0 ** np.arange(-1022, 1024),
                        np.sqrt(0.5) * (1 + np.linspace(-1e-15, 1e-15, 11)),
                        np.sqrt(2.0) * (1 + np.linspace(-1e-15, 1e-15, 11)),
                        [np.finfo(float).tiny, np.finfo(float).max, 1.0]])
    out = np.empty_like(x)
    log_of(x, out)
    ref = np.log(x)
    assert np.all(np.abs(out - ref) <= 4 * np.spacing(np.maximum(np.abs(ref), 1.0)))


def test_p2p_at_tiny_and_huge_distances():
    x = np.array([[0.0, 0.0], [1e-150, 0.0], [1.0, 1.0], [1e150, 0.0]])
    res = F.fmm(x, [1.0, 2.0, 3.0, 4.0])
    pd, gd = F.direct(x, [1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(res.potential, pd, rtol=1e-14)
    np.testing.assert_allclose(res.gradient, gd, rtol=1e-14)


def test_warm_calls_do_not_recompile():
    # new sizes, separate targets and prebuilt trees reuse the compiled kernels (ndarray
    # arguments; only p is a compile-time parameter)
    from fmnbench.kernels import fmm_ops, lists

    kernels = [getattr(m, n) for m in (fmm_ops, lists) for n in dir(m)
               if hasattr(getattr(getattr(m, n), "_primal", None), "compiled_kernels")]
    if not kernels:
        pytest.skip("this Taichi version keeps compiled kernels elsewhere")

    def compiled():
        return {k.__name__: len(k._primal.compiled_kernels) for k in kernels}

    rng = np.random.default_rng(12)
    x = _clusters(rng, 3000)
    F.fmm(x, rng.normal(size=len(x)))
    F.fmm(x, rng.normal(size=len(x)), targets=x[:100] + 0.01)
    before = compiled()
    for n in (500, 7000):
        y = _uniform(rng, n)
        F.fmm(y, rng.normal(size=n))
        F.fmm(y, rng.normal(size=n), targets=_clusters(rng, n // 2))
    assert compiled() == before


def test_fmm_leaf_size_rule():
    # about 1.6 points per expansion term, capped: the FMM's own tree, not FMMLIB2D's table
    assert [F.fmm_leaf_size(p) for p in (2, 10, 19, 31, 40)] == [5, 18, 32, 51, 64]
    plan = F.plan(np.random.default_rng(0).uniform(-1, 1, (500, 2)), np.ones(500), eps=0.5e-3)
    assert plan.tree.leaf_size == F.fmm_leaf_size(F.nterms(0.5e-3))


def test_few_sources_many_targets_direct_rows_and_accuracy():
    """A swarm of targets in the field of a few charges (the motion step's shape): the direct
    rows hold only boxes with sources, found from the source leaves' own adjacency rows; they
    are the rows of the target leaves' filtered rows (the other way, forced), and the FMM
    meets the direct sum."""
    rng = np.random.default_rng(11)
    sources = np.concatenate([rng.uniform(-1, 1, (40, 2)), _clusters(rng, 30)])
    q = rng.uniform(-1, 1, len(sources))
    targets = np.concatenate([rng.uniform(-1, 1, (6000, 2)), _clusters(rng, 2000)])
    plan = F.plan(sources, q, targets=targets, eps=0.5e-3, leaf_size=6)
    assert 4 * len(plan.src_leaves) < len(plan.trg_leaves)  # the source leaves' rows
    d = plan.idx_direct[:plan.ptr_direct[-1]]
    assert len(d) and (plan.nsrc[d] > 0).all()
    row_of = np.full(plan.B, -1, np.int64)
    row_of[plan.trg_leaves] = np.arange(len(plan.trg_leaves))
    has_src = plan.nsrc > 0
    few = plan._adjacent_sources(row_of, has_src)
    plan.src_leaves = np.concatenate([plan.src_leaves] * 4 + [plan.trg_leaves])  # force
    many = plan._adjacent_sources(row_of, has_src)
    np.testing.assert_array_equal(few[0], many[0])
    np.testing.assert_array_equal(few[1], many[1])
    assert few[0][-1] > 0
    for eps in (0.5e-3, 0.5e-6):
        pot, grad = F.fmm(sources, q, targets=targets, eps=eps)[:2]
        dpot, dgrad = F.direct(sources, q, targets=targets)
        assert _rel(pot, dpot) < eps and _rel(grad, dgrad) < eps

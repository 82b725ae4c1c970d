"""2-D Laplace fast multipole method on the FMMLIB2D quad-tree (Taichi kernels).

For sources y_j with real charges q_j and targets x_i::

    potential_i = sum_j q_j log|x_i - y_j|,      gradient_i = grad_{x_i} potential_i.

Pairs at distance exactly 0 contribute nothing; in particular, when ``targets`` is None the
sources are the targets and each source's self-interaction is excluded (so are coincident
duplicates). The algorithm is Greengard–Rokhlin's adaptive FMM with complex-variable
multipole/local expansions scaled by box size, on the adaptive, non-level-restricted tree of
:func:`fmnbench.tree.quadtree` with interaction lists 1-4 (:mod:`fmnbench.kernels.lists`).

Stages run in this order, each timed in ``FMMResult.timings``: tree, lists, p2m, m2m, m2l,
p2l, l2l, l2p, m2p, p2p (plus ``total``).

With separate targets the tree is ``quadtree(targets, extra_points=sources)``, i.e. the
targets are the tree's vertices, so the same tree can be handed to ``fmnbench.fmn(targets,
tree=...)``.

Every stage runs in the tree's working frame (:func:`fmnbench.core.validate.frame_of`): an exact
power-of-two scaling ``w = (x - shift) 2**e`` that keeps squared distances and box sides finite
and normal (the identity for ordinary inputs, e.g. points in [-1, 1]^2). The results are mapped
back exactly where possible: ``log|w - w_j| = log|x - x_j| + e log 2``, so the potential is
shifted by ``-e log 2`` times the charge that interacts with each target, and the gradient is
multiplied by ``2**e`` (exact).
"""

from __future__ import annotations

import functools
import math
import time
from typing import NamedTuple

import numpy as np

from ..core import runtime
from ..core.validate import (
    Frame,
    as_charges,
    as_points,
    check_count,
    check_eps,
    check_instance,
    check_leaf_size,
    frame_of,
)
from ..tree.build import QuadTree, quadtree
from .fmm_plan import SERIAL_BOXES, _pairs, _Plan

#: Largest expansion order whose M2L, P2M and P2L kernels are compiled unrolled (M2L's compile
#: time grows about as p^3.5: ~2 s at p = 19, ~8 s at p = 28); larger p use the loop kernels.
UNROLL_MAX_P = 30

_STAGES = ("tree", "lists", "p2m", "m2m", "m2l", "p2l", "l2l", "l2p", "m2p", "p2p")


class FMMResult(NamedTuple):
    potential: np.ndarray  # (Nt,)
    gradient: np.ndarray | None  # (Nt, 2), None when grad=False
    tree: QuadTree | None  # when return_tree=True
    timings: dict | None  # per-stage wall seconds when return_timings=True
    p: int  # number of expansion terms


def nterms(eps: float) -> int:
    """FMMLIB2D's rule: the smallest p >= 2 with (sqrt(2)/2)^p / 1.5^(p+1) < eps."""
    eps = check_eps(eps)
    p = 2
    while (math.sqrt(2) / 2) ** p / 1.5 ** (p + 1) >= eps:
        p += 1
    return p


#: The FMM's own leaf size is about this many points per expansion term (see fmm_leaf_size).
FMM_LEAF_PER_TERM = 1.6
FMM_LEAF_MAX = 64


def fmm_leaf_size(p: int) -> int:
    """Leaf size of the tree :func:`fmm` builds for itself at expansion order ``p``:
    ``min(round(1.6 (p + 1)), 64)`` (32 at p = 19, eps = 0.5e-6).

    A departure from FMMLIB2D's precision table (15 at eps = 0.5e-6), which the FMN keeps. A
    leaf of n points costs about 9 n^2 direct pairs with its neighbours; split, its children
    cost 9 n^2 / 4 pairs plus about 4 x 27 M2L translations, so splitting pays above
    n ~ 4 sqrt(c_M2L / c_pair): with this machine's kernel rates (bench/roofline.py: one M2L
    at p = 19 costs ~66 P2P pairs) that is ~32, and it grows like p because an M2L costs
    ~p^2. Measured (uniform points, eps 0.5e-6): at N = 1e6 the FMM takes ~2.5x less time
    than with the table's 15, and at 3e6 and 1e7 leaf sizes 20-40 are within noise of each
    other; accuracy is the same or better (more pairs are summed directly)."""
    return int(min(round(FMM_LEAF_PER_TERM * (int(p) + 1)), FMM_LEAF_MAX))


@functools.lru_cache(maxsize=8)
def _binomials(n: int) -> np.ndarray:
    c = np.zeros((n + 1, n + 1))
    for i in range(n + 1):
        c[i, 0] = 1.0
        for k in range(1, i + 1):
            c[i, k] = c[i - 1, k - 1] + (c[i - 1, k] if k < i else 0.0)
    return c


@functools.lru_cache(maxsize=8)
def _m2l_offsets(p: int):
    """For the 7 x 7 integer offsets d = dx + i dy (row o = 7 (dx + 3) + dy + 3): d^-k for
    k = 0..p as (49, p+1, 2) re/im, and log|d| (49,); the centre row (d = 0) is unused."""
    dx, dy = np.divmod(np.arange(49), 7)
    d = (dx - 3) + 1j * (dy - 3)
    d[24] = 1.0
    inv = np.ones((49, p + 1), complex)
    inv[:, 1:] = np.cumprod(np.broadcast_to((1.0 / d)[:, None], (49, p)), axis=1)
    return np.ascontiguousarray(np.stack([inv.real, inv.imag], axis=-1)), np.log(np.abs(d))


@functools.lru_cache(maxsize=8)
def _child_shifts(p: int):
    """Offsets of the quadrant-q child's centre from its parent's, in parent sides:
    d_q = (+-1/4) + i (+-1/4) (x sign from bit 0 of q, y from bit 1); returns d_q^l and
    (1/(2 d_q))^l for l = 0..p as (4, p+1, 2) re/im tables."""
    q = np.arange(4)
    d = np.where(q & 1, 0.25, -0.25) + 1j * np.where(q & 2, 0.25, -0.25)

    def powers(z):
        out = np.ones((4, p + 1), complex)
        out[:, 1:] = np.cumprod(np.broadcast_to(z[:, None], (4, p)), axis=1)
        return np.ascontiguousarray(np.stack([out.real, out.imag], axis=-1))

    return powers(d), powers(0.5 / d)


def _check_tree(tree, targets_given: bool, sources, targets) -> QuadTree:
    check_instance(tree, QuadTree, "tree", "fmnbench.QuadTree (or None)")

    def same(a, b):  # (the very array, as a motion step passes it: finite, so equal)
        return a is b or (a.shape == b.shape and np.array_equal(a, b))

    if not targets_given:
        if not same(tree.vertices, sources):
            raise ValueError(
                "tree was not built on these sources (its vertices must be the sources)")
    else:
        if not same(tree.vertices, targets):
            raise ValueError(
                "tree was not built on these targets (its vertices must be the targets)")
        if not same(tree.extra_points, sources):
            raise ValueError("tree was not built with these sources as extra_points")
    return tree


def _prepare(sources, charges, targets, eps, leaf_size):
    sources = as_points(sources, "sources")
    check_count(len(sources), "sources")
    charges = as_charges(charges, len(sources))
    targets_given = targets is not None
    targets = as_points(targets, "targets") if targets_given else sources
    check_count(len(targets), "targets")
    eps = check_eps(eps)
    if leaf_size is not None:
        leaf_size = check_leaf_size(leaf_size)
    return sources, charges, targets, targets_given, eps, leaf_size


def _coincident_charge(sources: np.ndarray, charges: np.ndarray, targets) -> np.ndarray:
    """For each target (each source when ``targets`` is None), the total charge of the sources
    at exactly its position: the pairs the kernels skip (distance 0)."""
    keys, inv = np.unique(_pairs(sources), return_inverse=True)
    inv = inv.reshape(-1)
    sums = np.bincount(inv, weights=charges, minlength=len(keys))
    if targets is None:
        return sums[inv]
    t = _pairs(targets)
    pos = np.minimum(np.searchsorted(keys, t), len(keys) - 1)
    return np.where(keys[pos] == t, sums[pos], 0.0)


def _to_caller(frame: Frame, pot, grad, sources, charges, targets):
    """Potential and gradient computed in the working ``frame`` -> the caller's units."""
    if frame.exponent == 0:
        return pot, grad
    interacting = math.fsum(charges.tolist()) - _coincident_charge(sources, charges, targets)
    pot = pot - frame.log_scale * interacting
    return pot, np.ldexp(grad, frame.exponent)


def _evaluate(plan: _Plan, timings: dict):
    import taichi as ti

    from ..kernels import fmm_ops as K

    p, B = plan.p, plan.B
    nt = len(plan.tpts)
    pot = np.zeros(nt)
    grad = np.zeros((nt, 2))
    # P2M and M2M write every row they fill (the boxes holding sources, the only ones read)
    M = np.empty((B, p + 1, 2))
    L = np.zeros((B, p + 1, 2))
    lb = plan.level_bounds
    tb, tl = plan.trg_boxes, plan.trg_leaves

    def stage(name, fn):
        t0 = time.perf_counter()
        fn()
        ti.sync()
        timings[name] = timings.get(name, 0.0) + time.perf_counter() - t0

    # The lists' kernels run over the boxes with something in their rows only (a swarm in a
    # field of a few charges: a tenth of the boxes or less), the same sums.
    tb2, ptr2 = plan.busy_rows(tb, plan.ptr2)
    tb4, ptr4 = plan.busy_rows(tb, plan.ptr4)
    tl3, ptr3 = plan.busy_rows(tl, plan.ptr3)
    tld, ptrd = plan.busy_rows(tl, plan.ptr_direct)
    # M2M and L2L loop over the quadrant tables at any p; M2L is unrolled with offset tables,
    # or a loop kernel for large p.
    # (the tables of a p, made once per process and shared: the kernels only read them)
    dpow, spow = _child_shifts(p)
    binom = _binomials(2 * p + 1)
    # one scratch row per parallel item of a launch: at most a level's boxes (or one, serial)
    rows = int(np.diff(lb).max()) if len(lb) > 1 else 1
    work = np.empty((max(rows, 1), p + 1, 2))

    def m2m(lo, hi, ids=plan.by_level, serial=False):
        K.m2m_tables(ids, lo, hi, int(serial), plan.children, plan.is_leaf, plan.nsrc, dpow,
                     spow, binom, p, M, work)

    # L2L from the parents' side (the four children of one parent in one item): the parents
    # holding targets by level, and four scratch rows per item.
    inner = plan.is_leaf == 0
    down_ids = plan.by_level[(inner & (plan.ntrg > 0))[plan.by_level]]
    dlb = np.searchsorted(plan.level[down_ids], np.arange(plan.depth + 2))
    down_work = np.empty((4 * max(int(np.diff(dlb).max()) if len(dlb) > 1 else 1, 1), p + 1, 2))

    def l2l(lo, hi, serial=False):
        K.l2l_children(down_ids, lo, hi, int(serial), plan.children, plan.ntrg, dpow, spow,
                       binom, p, L, down_work)

    if p <= UNROLL_MAX_P:
        shifts, log_d = _m2l_offsets(p)

        def m2l():
            K.m2l_unrolled(tb2, ptr2, plan.idx2, plan.ix, plan.iy, plan.side, shifts, log_d,
                           p, M, L)
    else:
        m2l_work = np.zeros((max(B, 1), p + 1, 2))
        kk = np.arange(p + 1)
        hankel = np.ascontiguousarray(binom[np.maximum(kk[:, None] + kk[None, :] - 1, 0),
                                            np.maximum(kk[None, :] - 1, 0)])

        def m2l():
            K.m2l(tb2, ptr2, plan.idx2, plan.center, plan.side, hankel, p, M, L, m2l_work)

    unrolled = p <= UNROLL_MAX_P
    # The boxes M2M fills (non-leaves holding sources), deepest level first: few when the
    # sources are few, then one serial launch does them all.
    up_ids = plan.by_level[(inner & (plan.nsrc > 0))[plan.by_level]][::-1].copy()
    # The top levels of L2L, while they hold at most SERIAL_BOXES boxes, in one serial launch.
    top = 1
    while top <= plan.depth and lb[top + 1] <= SERIAL_BOXES:
        top += 1

    def up():
        if len(up_ids) <= SERIAL_BOXES:
            if len(up_ids):
                m2m(0, len(up_ids), up_ids, True)
            return
        for lev in range(plan.depth - 1, -1, -1):
            if lb[lev + 1] > lb[lev]:
                m2m(int(lb[lev]), int(lb[lev + 1]))

    def down():
        # children of levels 1 .. top - 1 (parents of levels 0 .. top - 2) in one serial launch
        if top > 1 and dlb[top - 1] > 0:
            l2l(0, int(dlb[top - 1]), True)
        for lev in range(top - 1, plan.depth):
            if dlb[lev + 1] > dlb[lev]:
                l2l(int(dlb[lev]), int(dlb[lev + 1]))

    p2m_kernel = K.p2m_unrolled if unrolled else K.p2m
    p2l_kernel = K.p2l_unrolled if unrolled else K.p2l
    if len(plan.src_leaves):
        stage("p2m", lambda: p2m_kernel(plan.src_leaves, plan.sstart, plan.send, plan.spts,
                                        plan.sq, plan.center, plan.side, p, M))
    stage("m2m", up)
    if len(tb2):
        stage("m2l", m2l)
    if len(tb4):
        stage("p2l", lambda: p2l_kernel(tb4, ptr4, plan.idx4, plan.is_leaf, plan.sstart,
                                        plan.send, plan.tstart, plan.tend, plan.spts, plan.sq,
                                        plan.center, plan.side, p, p, L))
    stage("l2l", down)
    if len(tl):
        stage("l2p", lambda: K.l2p(tl, plan.tstart, plan.tend, plan.tpts, plan.center,
                                   plan.side, p, L, pot, grad))
    if len(tl3):
        stage("m2p", lambda: K.m2p(tl3, ptr3, plan.idx3, plan.sstart, plan.send,
                                   plan.tstart, plan.tend, plan.tpts, plan.center, plan.side, p,
                                   p, M, pot, grad))
    if len(tld):
        stage("p2p", lambda: K.p2p(tld, ptrd, plan.idx_direct, plan.sstart, plan.send,
                                   plan.tstart, plan.tend, plan.spts, plan.sq, plan.tpts, pot,
                                   grad))
    out_pot = np.empty(nt)
    out_grad = np.empty((nt, 2))
    out_pot[plan.torder] = pot
    out_grad.view(np.complex128).reshape(-1)[plan.torder] = _pairs(grad)
    return out_pot, out_grad


def fmm(sources, charges, targets=None, eps: float = 0.5e-6, grad: bool = True,
        leaf_size: int | None = None, return_tree: bool = False, return_timings: bool = False,
        tree: QuadTree | None = None) -> FMMResult:
    """Potential and gradient of ``sum_j q_j log|x - y_j|`` at the targets (see module doc).

    ``targets=None`` evaluates at the sources, self-interaction excluded. ``eps`` in (0, 1)
    sets the expansion order p (:func:`nterms`). Unless ``leaf_size`` is given, the FMM builds
    its tree with its own leaf size :func:`fmm_leaf_size` (p), not FMMLIB2D's table: to reuse
    the returned tree for the paper's FMN pass ``leaf_size=leaf_size_for_eps(eps)`` (as
    :class:`fmnbench.motion.Simulation` does). A prebuilt ``tree`` must have the targets (or
    the sources when targets is None) as vertices and, with separate targets, the sources as
    extra points.
    """
    t_start = time.perf_counter()
    sources, charges, targets, targets_given, eps, leaf_size = _prepare(
        sources, charges, targets, eps, leaf_size)
    p = nterms(eps)
    if leaf_size is None:
        leaf_size = fmm_leaf_size(p)
    timings = {s: 0.0 for s in _STAGES}
    nt = len(targets)
    if tree is not None:
        tree = _check_tree(tree, targets_given, sources, targets)
    if (len(sources) == 0 or nt == 0) and tree is None and not return_tree:
        pot, g = np.zeros(nt), np.zeros((nt, 2))
    else:
        runtime.ensure_init()
        t0 = time.perf_counter()
        if tree is None:
            if targets_given:
                tree = quadtree(targets, leaf_size=leaf_size, eps=eps, extra_points=sources)
            else:
                tree = quadtree(sources, leaf_size=leaf_size, eps=eps)
        t1 = time.perf_counter()
        timings["tree"] = t1 - t0
        if len(sources) == 0 or nt == 0:
            pot, g = np.zeros(nt), np.zeros((nt, 2))
        else:
            plan = _Plan(tree, targets_given, sources, charges, p)
            timings["lists"] = time.perf_counter() - t1
            pot, g = _evaluate(plan, timings)
            pot, g = _to_caller(tree.frame, pot, g, sources, charges,
                                targets if targets_given else None)
    timings["total"] = time.perf_counter() - t_start
    return FMMResult(pot, g if grad else None, tree if return_tree else None,
                     timings if return_timings else None, p)


def plan(sources, charges, targets=None, eps: float = 0.5e-6, leaf_size=None, tree=None):
    """The tree and interaction lists :func:`fmm` would use (for inspection and tests)."""
    sources, charges, targets, targets_given, eps, leaf_size = _prepare(
        sources, charges, targets, eps, leaf_size)
    runtime.ensure_init()
    if leaf_size is None:
        leaf_size = fmm_leaf_size(nterms(eps))
    if tree is None:
        tree = (quadtree(targets, leaf_size=leaf_size, eps=eps, extra_points=sources)
                if targets_given else quadtree(sources, leaf_size=leaf_size, eps=eps))
    else:
        tree = _check_tree(tree, targets_given, sources, targets)
    return _Plan(tree, targets_given, sources, charges, nterms(eps))


def direct(sources, charges, targets=None, grad: bool = True):
    """Exact O(N·M) sums (Taichi kernel) with the same zero-distance rule as :func:`fmm`, in
    the working frame of sources and targets (see the module notes).

    Returns ``(potential, gradient)``; gradient is None when ``grad`` is False.
    """
    sources = as_points(sources, "sources")
    charges = as_charges(charges, len(sources))
    targets_given = targets is not None
    targets = as_points(targets, "targets") if targets_given else sources
    nt = len(targets)
    pot, g = np.zeros(nt), np.zeros((nt, 2))
    if nt and len(sources):
        runtime.ensure_init()
        from ..kernels.direct import direct_sum

        frame = frame_of(sources, targets) if targets_given else frame_of(sources)
        ws = frame.to_work(sources)
        wt = frame.to_work(targets) if targets_given else ws
        direct_sum(ws, charges, wt, pot, g)
        pot, g = _to_caller(frame, pot, g, sources, charges, targets if targets_given else None)
    return pot, (g if grad else None)

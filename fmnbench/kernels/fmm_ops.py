"""Taichi kernels of the 2-D Laplace FMM (Greengard–Rokhlin complex-variable expansions).

The potential of charges q_j at z_j is Re f(z) with f(z) = sum_j q_j log(z - z_j); the gradient
is (Re f'(z), -Im f'(z)). Expansions are scaled by the box side r:

* multipole of box c (centre z_c): f(z) = a_0 log(z - z_c) + sum_k A_k (r/(z - z_c))^k;
* local of box b (centre z_b):     f(z) = sum_l B_l ((z - z_b)/r)^l  (only Re B_0 is kept).

Complex numbers are ``vec2`` (re, im). Expansion arrays are (B, p+1) ndarrays of vec2;
``work`` is a (rows, p+1) vec2 scratch array, one private row per parallel item. Every kernel
writes each output slot from one parallel item only, so no atomics are needed. Pairs at
distance exactly 0 contribute nothing (P2P skips them; expansions only meet separated boxes).

Speed: LLVM vectorises straight-line code (SLP) but not Taichi's inner loops, so M2L (most of
a warm FMM's translations) has an ``*_unrolled`` variant for a compile-time p (binomials as
constants, geometry from small offset tables, expansions in registers), as do P2M and P2L;
M2M and L2L (about 1% of a warm FMM) loop over tables instead, whose compile costs a fresh
process far less than an unrolled copy. The kernels that
evaluate at targets work on blocks of ``LANES`` targets with a log in plain arithmetic.
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.

import functools
import math

import taichi as ti

from .types import f64_1d, f64_2d, i32_1d, i32_2d, i64_1d

vec2 = ti.math.vec2

c_2d = ti.types.ndarray(dtype=vec2, ndim=2)


# The unrolled expansions' constants, made once in Python: the loops over them hand each copy
# its term's index and coefficient, so Taichi's front end transforms no ``math.comb`` call
# per copy (it walks a ``ti.static`` argument's AST at every visit: ~40% of the FMM
# kernels' nodes at p = 19). Same constants, same order, so the same IR.

#: 1 / (2k + 1) for k = 9, ..., 0: the Horner coefficients of :func:`_log`'s series.
_LOG_SERIES = tuple(1.0 / (2 * k + 1) for k in range(9, -1, -1))


@functools.cache
def _m2l_terms(l: int, p: int) -> tuple:
    """(k, C(l+k-1, k-1)) for k = 1..p: the M2L terms of local order l."""
    return tuple((k, float(math.comb(l + k - 1, k - 1))) for k in range(1, p + 1))


@ti.func
def cmul(a, b):
    return vec2(a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0])


@ti.func
def cinv(a):
    d = a[0] * a[0] + a[1] * a[1]
    return vec2(a[0] / d, -a[1] / d)


# ---- evaluation at targets, LANES at a time ------------------------------------------------------
#: Targets per block in the kernels that evaluate at targets: one pass over a source box (or
#: expansion) serves the block, and the per-target arithmetic, written across the block's lanes,
#: vectorises. The last block of a box repeats its last target and drops the copies.
LANES = 8


@ti.func
def _log(x: ti.f64) -> ti.f64:
    """log(x) for finite normal x > 0 in plain arithmetic, which LLVM can vectorise (a libm call
    it cannot): x = 2^e m with m in [sqrt(1/2), sqrt(2)), log m = 2 atanh(s) with
    s = (m-1)/(m+1), |s| < 0.172, summed to s^21 (truncation < 1e-18 relative; about 1 ulp in
    all). The callers pass squared distances computed in the kernel, which are never subnormal:
    Taichi's CPU threads flush subnormal results to zero (and P2P drops r^2 = 0)."""
    bits = ti.bit_cast(x, ti.i64)
    e = ti.cast((bits >> ti.i64(52)) & ti.i64(0x7FF), ti.i32) - 1023
    m = ti.bit_cast((bits & ti.i64(0x000FFFFFFFFFFFFF)) | ti.i64(0x3FF0000000000000), ti.f64)
    big = m > 1.4142135623730951
    m = ti.select(big, 0.5 * m, m)
    e = ti.select(big, e + 1, e)
    s = (m - 1.0) / (m + 1.0)
    z = s * s
    poly = 1.0 / 21.0
    for c in ti.static(_LOG_SERIES):
        poly = poly * z + c
    return ti.cast(e, ti.f64) * 0.6931471805599453 + 2.0 * s * poly


@ti.func
def _lane_points(tpts: ti.template(), i0: ti.i32, i1: ti.i32):
    """x and y of the targets i0 .. i0 + LANES - 1 (lanes past i1 - 1 repeat it)."""
    px = ti.Vector.zero(ti.f64, LANES)
    py = ti.Vector.zero(ti.f64, LANES)
    for l in ti.static(range(LANES)):
        i = ti.min(i0 + l, i1 - 1)
        px[l] = tpts[i, 0]
        py[l] = tpts[i, 1]
    return px, py


@ti.func
def _lane_store(pot: ti.template(), grad: ti.template(), i0: ti.i32, i1: ti.i32, f, gx, gy):
    """Add (f, gx, gy) of lanes i0 .. i1 - 1 to the potential and gradient."""
    for l in ti.static(range(LANES)):
        i = i0 + l
        if i < i1:
            pot[i] += f[l]
            grad[i, 0] += gx[l]
            grad[i, 1] += gy[l]


@ti.func
def _p2p_lanes(px, py, spts: ti.template(), sq: ti.template(), j0: ti.i32, j1: ti.i32):
    """(potential, grad x, grad y) at the lane targets of the sources j0 .. j1 - 1."""
    f = ti.Vector.zero(ti.f64, LANES)
    gx = ti.Vector.zero(ti.f64, LANES)
    gy = ti.Vector.zero(ti.f64, LANES)
    for j in range(j0, j1):
        sx = spts[j, 0]
        sy = spts[j, 1]
        qj = sq[j]
        for l in ti.static(range(LANES)):
            dx = px[l] - sx
            dy = py[l] - sy
            r2 = dx * dx + dy * dy
            apart = r2 > 0.0
            q = ti.select(apart, qj, 0.0)
            r2 = ti.select(apart, r2, 1.0)
            inv = q / r2
            f[l] += q * _log(r2)
            gx[l] += inv * dx
            gy[l] += inv * dy
    return 0.5 * f, gx, gy


# ---- upward pass ------------------------------------------------------------------------------
@ti.func
def _sub_log_series(E: ti.template(), b: ti.i32, q: ti.f64, z: vec2, p: ti.i32):
    """``E[b, k] -= (q / k) z^k`` for k = 1..p, the series of ``q log(1 - z)``: P2M's terms with
    ``z = (z_j - z_c) / r``, P2L's with ``z = r / (z_j - z_b)``."""
    zk = vec2(1.0, 0.0)
    for k in range(1, p + 1):
        zk = cmul(zk, z)
        E[b, k] = E[b, k] - (q / k) * zk


@ti.func
def _sub_log_series_regs(er, ei, q: ti.f64, zr: ti.f64, zi: ti.f64, p: ti.template()):
    """:func:`_sub_log_series` on an expansion held in registers (``er``, ``ei``: its real and
    imaginary parts, vectors of p + 1), for a compile-time ``p``; returns them updated."""
    kr = zr
    ki = zi
    for k in ti.static(range(1, p + 1)):
        if ti.static(k > 1):
            kr, ki = kr * zr - ki * zi, kr * zi + ki * zr
        c = q / k
        er[k] -= c * kr
        ei[k] -= c * ki
    return er, ei


@ti.kernel
def p2m(leaves: i32_1d, sstart: i32_1d, send: i32_1d, spts: f64_2d, sq: f64_1d,
        center: f64_2d, side: f64_1d, p: ti.i32, M: c_2d):
    for t in range(leaves.shape[0]):
        b = leaves[t]
        r = side[b]
        cx = center[b, 0]
        cy = center[b, 1]
        for k in range(p + 1):
            M[b, k] = vec2(0.0, 0.0)
        for j in range(sstart[b], send[b]):
            z = vec2((spts[j, 0] - cx) / r, (spts[j, 1] - cy) / r)
            q = sq[j]
            M[b, 0] = M[b, 0] + vec2(q, 0.0)
            _sub_log_series(M, b, q, z, p)


@ti.kernel
def p2m_unrolled(leaves: i32_1d, sstart: i32_1d, send: i32_1d, spts: f64_2d, sq: f64_1d,
                 center: f64_2d, side: f64_1d, p: ti.template(), M: c_2d):
    """:func:`p2m` for a compile-time ``p``: the expansion stays in registers over the leaf's
    sources (the loop kernel reads and writes M[b, k] for every source and term)."""
    for t in range(leaves.shape[0]):
        b = leaves[t]
        r = side[b]
        cx = center[b, 0]
        cy = center[b, 1]
        mr = ti.Vector.zero(ti.f64, p + 1)
        mi = ti.Vector.zero(ti.f64, p + 1)
        for j in range(sstart[b], send[b]):
            zr = (spts[j, 0] - cx) / r
            zi = (spts[j, 1] - cy) / r
            q = sq[j]
            mr[0] += q
            mr, mi = _sub_log_series_regs(mr, mi, q, zr, zi, p)
        for k in ti.static(range(p + 1)):
            M[b, k] = vec2(mr[k], mi[k])


@ti.kernel
def m2m_tables(ids: i32_1d, lo: ti.i32, hi: ti.i32, serial: ti.i32, children: i32_2d,
               is_leaf: i32_1d, nsrc: i32_1d, dpow: c_2d, spow: c_2d, binom: f64_2d,
               p: ti.i32, M: c_2d, work: c_2d):
    """Multipoles of the non-leaf source boxes ids[lo:hi] from their children. A child in
    quadrant q sits at d_q = (+-1/4, +-1/4) parent sides from the parent's centre, with half
    its side, so b_l = d_q^l (-a_0 / l + sum_k C(l-1, k-1) (1/(2 d_q))^k A_k) needs only the
    tables ``dpow[q, l]`` = d_q^l and ``spow[q, k]`` = (1/(2 d_q))^k and the binomials
    ``binom[i, j]`` = C(i, j); ``work``: one scratch row per parallel item.

    Loops over the tables at run time, for any p, rather than a copy per term: M2M is ~1% of
    a warm FMM, and an unrolled copy at p = 19 cost a fresh process ~0.2 s of Taichi's
    front end and LLVM's compile (``bench/bench_cold_kernels.py``).

    ``serial``: ids[lo:hi] may span several levels, children before parents, run in order on one
    thread (one launch for few boxes); otherwise ids[lo:hi] is one level, in parallel.
    ``serial`` is a runtime flag, not a template, so one compiled kernel serves both."""
    for w in range(ti.select(serial != 0, 1, hi - lo)):  # one item, or one per row
        for t in range(ti.select(serial != 0, 0, w), ti.select(serial != 0, hi - lo, w + 1)):
            b = ids[lo + t]
            if is_leaf[b] == 0 and nsrc[b] > 0:
                for l in range(p + 1):
                    M[b, l] = vec2(0.0, 0.0)
                for q in range(4):
                    c = children[b, q]
                    if c >= 0:
                        if nsrc[c] > 0:
                            a0 = M[c, 0][0]
                            for k in range(1, p + 1):
                                work[w, k] = cmul(M[c, k], spow[q, k])
                            M[b, 0] = M[b, 0] + vec2(a0, 0.0)
                            for l in range(1, p + 1):
                                v = vec2(-a0 / l, 0.0)
                                for k in range(1, l + 1):
                                    v += binom[l - 1, k - 1] * work[w, k]
                                M[b, l] = M[b, l] + cmul(v, dpow[q, l])


# ---- translations to local expansions -----------------------------------------------------------
@ti.kernel
def m2l(boxes: i32_1d, ptr: i64_1d, idx: i32_1d, center: f64_2d, side: f64_1d, hankel: f64_2d,
        p: ti.i32, M: c_2d, L: c_2d, work: c_2d):
    """L[b] += M2L of the multipoles of list 2 of b; rows of ptr are positions t in boxes.
    ``hankel[l, k]`` = C(l+k-1, k-1)."""
    for t in range(boxes.shape[0]):
        b = boxes[t]
        rb = side[b]
        for s in range(ti.cast(ptr[t], ti.i32), ti.cast(ptr[t + 1], ti.i32)):
            c = idx[s]
            w = vec2(center[c, 0] - center[b, 0], center[c, 1] - center[b, 1])
            iw = cinv(w)
            x = (-side[c]) * iw
            y = rb * iw
            a0 = M[c, 0][0]
            b0 = vec2(a0 * 0.5 * ti.log(w[0] * w[0] + w[1] * w[1]), 0.0)
            xk = vec2(1.0, 0.0)
            for k in range(1, p + 1):
                xk = cmul(xk, x)
                u = cmul(M[c, k], xk)
                work[t, k] = u
                b0 += u
            L[b, 0] = L[b, 0] + b0
            yl = vec2(1.0, 0.0)
            for l in range(1, p + 1):
                yl = cmul(yl, y)
                acc = vec2(-a0 / l, 0.0)
                for k in range(1, p + 1):
                    acc += hankel[l, k] * work[t, k]
                L[b, l] = L[b, l] + cmul(yl, acc)


@ti.kernel
def m2l_unrolled(boxes: i32_1d, ptr: i64_1d, idx: i32_1d, ix: i64_1d, iy: i64_1d, side: f64_1d,
                 shifts: c_2d, log_d: f64_1d, p: ti.template(), M: c_2d, L: c_2d):
    """:func:`m2l` for a compile-time ``p``, fully unrolled, using that list 2 of b holds boxes
    c of b's level only: with d = (ix[c] - ix[b]) + i (iy[c] - iy[b]), an integer offset in
    [-3, 3]^2, the translation needs only ``shifts[o, k]`` = d^-k and ``log_d[o]`` = log|d|,
    o = 7 (dx + 3) + dy + 3. The binomials are compile-time constants and each target's local
    expansion stays in registers across its list."""
    for t in range(boxes.shape[0]):
        b = boxes[t]
        log_r = ti.log(side[b])
        lr = ti.Vector.zero(ti.f64, p + 1)
        li = ti.Vector.zero(ti.f64, p + 1)
        for s in range(ti.cast(ptr[t], ti.i32), ti.cast(ptr[t + 1], ti.i32)):
            c = idx[s]
            o = ti.cast(7 * (ix[c] - ix[b] + 3) + iy[c] - iy[b] + 3, ti.i32)
            a0 = M[c, 0][0]
            # u_k = A_k (-1/d)^k; L_0 += a0 log|w| + sum_k u_k
            ur = ti.Vector.zero(ti.f64, p + 1)
            ui = ti.Vector.zero(ti.f64, p + 1)
            lr[0] += a0 * (log_r + log_d[o])
            for k in ti.static(range(1, p + 1)):
                m = M[c, k]
                y = shifts[o, k]
                sg = ti.static(-1.0 if k % 2 else 1.0)
                ur[k] = sg * (m[0] * y[0] - m[1] * y[1])
                ui[k] = sg * (m[0] * y[1] + m[1] * y[0])
                lr[0] += ur[k]
                li[0] += ui[k]
            # L_l += d^-l (-a0 / l + sum_k C(l+k-1, k-1) u_k)
            for l in ti.static(range(1, p + 1)):
                ar = -a0 / l
                ai = 0.0
                for k, h in ti.static(_m2l_terms(l, p)):
                    ar += h * ur[k]
                    ai += h * ui[k]
                y = shifts[o, l]
                lr[l] += ar * y[0] - ai * y[1]
                li[l] += ar * y[1] + ai * y[0]
        for l in ti.static(range(p + 1)):
            L[b, l] = L[b, l] + vec2(lr[l], li[l])


@ti.kernel
def p2l(boxes: i32_1d, ptr: i64_1d, idx: i32_1d, is_leaf: i32_1d, sstart: i32_1d, send: i32_1d,
        tstart: i32_1d, tend: i32_1d, spts: f64_2d, sq: f64_1d, center: f64_2d, side: f64_1d,
        p: ti.i32, direct_max: ti.i32, L: c_2d):
    """List 4: sources of leaves c into the local expansion of b, except when b is a leaf with
    at most ``direct_max`` targets (:func:`p2p` sums those directly)."""
    for t in range(boxes.shape[0]):
        b = boxes[t]
        r = side[b]
        cx = center[b, 0]
        cy = center[b, 1]
        if not (is_leaf[b] == 1 and (tend[b] - tstart[b]) <= direct_max):
            for s in range(ti.cast(ptr[t], ti.i32), ti.cast(ptr[t + 1], ti.i32)):
                c = idx[s]
                for j in range(sstart[c], send[c]):
                    y = vec2(spts[j, 0] - cx, spts[j, 1] - cy)
                    q = sq[j]
                    L[b, 0] = L[b, 0] + vec2(q * 0.5 * ti.log(y[0] * y[0] + y[1] * y[1]), 0.0)
                    _sub_log_series(L, b, q, r * cinv(y), p)


@ti.kernel
def p2l_unrolled(boxes: i32_1d, ptr: i64_1d, idx: i32_1d, is_leaf: i32_1d, sstart: i32_1d,
                 send: i32_1d, tstart: i32_1d, tend: i32_1d, spts: f64_2d, sq: f64_1d,
                 center: f64_2d, side: f64_1d, p: ti.template(), direct_max: ti.i32, L: c_2d):
    """:func:`p2l` for a compile-time ``p``: the local expansion of b stays in registers over
    all sources of its list 4."""
    for t in range(boxes.shape[0]):
        b = boxes[t]
        r = side[b]
        cx = center[b, 0]
        cy = center[b, 1]
        direct = is_leaf[b] == 1 and (tend[b] - tstart[b]) <= direct_max
        if not direct and ptr[t + 1] > ptr[t]:
            lr = ti.Vector.zero(ti.f64, p + 1)
            li = ti.Vector.zero(ti.f64, p + 1)
            for s in range(ti.cast(ptr[t], ti.i32), ti.cast(ptr[t + 1], ti.i32)):
                c = idx[s]
                for j in range(sstart[c], send[c]):
                    yr = spts[j, 0] - cx
                    yi = spts[j, 1] - cy
                    q = sq[j]
                    d = yr * yr + yi * yi
                    lr[0] += q * 0.5 * ti.log(d)
                    # z = r / y
                    lr, li = _sub_log_series_regs(lr, li, q, r * (yr / d), r * (-yi / d), p)
            for k in ti.static(range(p + 1)):
                L[b, k] = L[b, k] + vec2(lr[k], li[k])


# ---- downward pass ------------------------------------------------------------------------------
@ti.kernel
def l2l_children(ids: i32_1d, lo: ti.i32, hi: ti.i32, serial: ti.i32, children: i32_2d,
                 ntrg: i32_1d, dpow: c_2d, spow: c_2d, binom: f64_2d, p: ti.i32, L: c_2d,
                 work: c_2d):
    """L[b] += the parent's local expansion shifted to b, for every child b holding targets
    of the parents ids[lo:hi], with the tables of :func:`m2m_tables` (b in quadrant q):
    L_m += (1/(2 d_q))^m sum_{l >= m} C(l, m) d_q^l B_l. Loops at run time, for any p (as
    :func:`m2m_tables`). One item per parent, its four children side by side: four
    independent sums per term (one child per item waited on one chain of additions), each
    child's in the same order of operations as one at a time. ``work``: four scratch rows
    per parallel item (row 4 w + q: the parent's terms times d_q^l).

    ``serial``: ids[lo:hi] may span several levels, parents first, run in order on one thread
    (the small top levels in one launch); otherwise ids[lo:hi] is one level."""
    for w in range(ti.select(serial != 0, 1, hi - lo)):  # one item, or one per row
        for t in range(ti.select(serial != 0, 0, w), ti.select(serial != 0, hi - lo, w + 1)):
            a = ids[lo + t]
            for l in range(p + 1):
                x = L[a, l]
                for q in range(4):  # (a runtime loop: one copy of the body to prepare)
                    work[4 * w + q, l] = cmul(x, dpow[q, l])
            for m in range(p + 1):
                v = ti.Matrix.zero(ti.f64, 4, 2)
                for l in range(m, p + 1):
                    c = binom[l, m]
                    for q in ti.static(range(4)):
                        y = c * work[4 * w + q, l]
                        v[q, 0] += y[0]
                        v[q, 1] += y[1]
                for q in ti.static(range(4)):
                    b = children[a, q]
                    if b >= 0:
                        if ntrg[b] > 0:
                            L[b, m] = L[b, m] + cmul(vec2(v[q, 0], v[q, 1]), spow[q, m])


# ---- evaluation at targets ----------------------------------------------------------------------
@ti.kernel
def l2p(leaves: i32_1d, tstart: i32_1d, tend: i32_1d, tpts: f64_2d, center: f64_2d,
        side: f64_1d, p: ti.i32, L: c_2d, pot: f64_1d, grad: f64_2d):
    """Local expansions at the targets of their leaves (Horner), LANES targets at a time."""
    for t in range(leaves.shape[0]):
        b = leaves[t]
        r = side[b]
        i1 = tend[b]
        for blk in range((i1 - tstart[b] + LANES - 1) // LANES):
            k0 = tstart[b] + LANES * blk
            px, py = _lane_points(tpts, k0, i1)
            ur = (px - center[b, 0]) / r
            ui = (py - center[b, 1]) / r
            fr = ti.Vector.zero(ti.f64, LANES) + L[b, p][0]
            fi = ti.Vector.zero(ti.f64, LANES) + L[b, p][1]
            gr = p * fr
            gi = p * fi
            for jj in range(p - 1):  # terms l = p - 1 .. 1 (f and f'), then l = 0 (f)
                l = p - 1 - jj
                c = L[b, l]
                fr, fi = fr * ur - fi * ui + c[0], fr * ui + fi * ur + c[1]
                gr, gi = gr * ur - gi * ui + l * c[0], gr * ui + gi * ur + l * c[1]
            c = L[b, 0]
            fr, fi = fr * ur - fi * ui + c[0], fr * ui + fi * ur + c[1]
            _lane_store(pot, grad, k0, i1, fr, gr / r, -gi / r)


@ti.kernel
def m2p(leaves: i32_1d, ptr: i64_1d, idx: i32_1d, sstart: i32_1d, send: i32_1d, tstart: i32_1d,
        tend: i32_1d, tpts: f64_2d, center: f64_2d, side: f64_1d, p: ti.i32,
        direct_max: ti.i32, M: c_2d, pot: f64_1d, grad: f64_2d):
    """List 3: multipoles of boxes c at the targets of leaf b, except boxes c with at most
    ``direct_max`` sources (:func:`p2p` sums those directly); LANES targets at a time."""
    for t in range(leaves.shape[0]):
        b = leaves[t]
        i1 = tend[b]
        for s in range(ti.cast(ptr[t], ti.i32), ti.cast(ptr[t + 1], ti.i32)):
            c = idx[s]
            if send[c] - sstart[c] > direct_max:
                r = side[c]
                a0 = M[c, 0][0]
                for blk in range((i1 - tstart[b] + LANES - 1) // LANES):
                    k0 = tstart[b] + LANES * blk
                    px, py = _lane_points(tpts, k0, i1)
                    dx = px - center[c, 0]
                    dy = py - center[c, 1]
                    d2 = dx * dx + dy * dy
                    # 1/dz and w = r/dz
                    zr = dx / d2
                    zi = -dy / d2
                    wr = r * zr
                    wi = r * zi
                    # s1 = sum_k A_k w^k, s2 = sum_k k A_k w^k by Horner
                    s1r = ti.Vector.zero(ti.f64, LANES) + M[c, p][0]
                    s1i = ti.Vector.zero(ti.f64, LANES) + M[c, p][1]
                    s2r = p * s1r
                    s2i = p * s1i
                    for jj in range(p - 1):
                        k = p - 1 - jj
                        m = M[c, k]
                        s1r, s1i = s1r * wr - s1i * wi + m[0], s1r * wi + s1i * wr + m[1]
                        s2r, s2i = s2r * wr - s2i * wi + k * m[0], s2r * wi + s2i * wr + k * m[1]
                    s1r, s1i = s1r * wr - s1i * wi, s1r * wi + s1i * wr
                    s2r, s2i = s2r * wr - s2i * wi, s2r * wi + s2i * wr
                    # f' = (a0 - s2) / dz
                    er = a0 - s2r
                    fpr = er * zr + s2i * zi
                    fpi = er * zi - s2i * zr
                    f = ti.Vector.zero(ti.f64, LANES)
                    for l in ti.static(range(LANES)):
                        f[l] = 0.5 * a0 * _log(d2[l]) + s1r[l]
                    _lane_store(pot, grad, k0, i1, f, fpr, -fpi)


@ti.kernel
def p2p(leaves: i32_1d, ptr: i64_1d, idx: i32_1d, sstart: i32_1d, send: i32_1d,
        tstart: i32_1d, tend: i32_1d, spts: f64_2d, sq: f64_1d, tpts: f64_2d, pot: f64_1d,
        grad: f64_2d):
    """Direct sums at the targets of leaf leaves[t] of the sources of the boxes
    idx[ptr[t]:ptr[t + 1]] (the leaf itself, list 1, and the direct parts of lists 3 and 4),
    LANES targets at a time."""
    for t in range(leaves.shape[0]):
        b = leaves[t]
        i1 = tend[b]
        r0 = ti.cast(ptr[t], ti.i32)
        r1 = ti.cast(ptr[t + 1], ti.i32)
        for blk in range((i1 - tstart[b] + LANES - 1) // LANES):
            k0 = tstart[b] + LANES * blk
            px, py = _lane_points(tpts, k0, i1)
            f = ti.Vector.zero(ti.f64, LANES)
            gx = ti.Vector.zero(ti.f64, LANES)
            gy = ti.Vector.zero(ti.f64, LANES)
            for r in range(r0, r1):
                c = idx[r]
                df, dgx, dgy = _p2p_lanes(px, py, spts, sq, sstart[c], send[c])
                f += df
                gx += dgx
                gy += dgy
            _lane_store(pot, grad, k0, i1, f, gx, gy)

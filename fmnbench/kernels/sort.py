"""Taichi kernels of a stable LSD radix sort of uint64 keys and their permutation.

One call of :func:`radix_pass` is one stable counting-sort pass on the digit
``(key >> shift) & (2**bits - 1)``: the keys are cut into chunks of ``chunk`` consecutive
entries, each chunk counts its digits into its own row of ``hist`` (parallel over chunks, plain
stores), a one-thread exclusive scan in (digit, chunk) order turns the counts into each chunk's
first output slot per digit, and each chunk scatters its keys in input order (parallel over
chunks again). Chunks are contiguous and scanned in order, so equal digits keep their input
order: the pass is stable, and LSD passes from the lowest digit up sort by the full key.

The driver (:func:`fmnbench.tree.morton_sort`) picks the digits and the ping-pong buffers.
Nothing here calls ``ti.init``: callers run :func:`fmnbench.core.runtime.ensure_init` first.
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.

import taichi as ti

from .types import i32_1d, u64_1d

#: Indices of any integer type (int32 between passes, int64 for the caller's permutation).
idx_1d = ti.types.ndarray(ndim=1)


@ti.kernel
def radix_pass(
    src_keys: u64_1d,
    src_idx: idx_1d,
    first: ti.i32,
    shift: ti.i32,
    bits: ti.i32,
    chunk: ti.i32,
    hist: i32_1d,
    dst_keys: u64_1d,
    dst_idx: idx_1d,
):
    """One stable pass over n >= 1 keys by the digit ``(key >> shift) & (2**bits - 1)``:
    ``dst_keys`` gets ``src_keys`` in digit order, ties in input order, ``dst_idx`` the entries of
    ``src_idx`` (with ``first`` != 0, the input positions 0..n-1 instead: ``src_idx`` is not
    read). ``hist`` holds at least ``ceil(n / chunk) * 2**bits`` int32 (scratch)."""
    n = src_keys.shape[0]
    n_chunks = (n - 1) // chunk + 1  # n >= 1; no int32 overflow up to n = 2**31 - 1
    radix = 1 << bits
    mask = ti.cast(radix - 1, ti.u64)
    sh = ti.cast(shift, ti.u64)
    ti.loop_config(block_dim=1)
    for c in range(n_chunks):
        base = c * radix
        for d in range(radix):
            hist[base + d] = 0
        for i in range(c * chunk, c * chunk + ti.min(chunk, n - c * chunk)):
            j = base + ti.cast((src_keys[i] >> sh) & mask, ti.i32)
            hist[j] = hist[j] + 1
    ti.loop_config(serialize=True)
    for _ in range(1):
        total = 0
        for d in range(radix):
            for c in range(n_chunks):
                j = c * radix + d
                count = hist[j]
                hist[j] = total
                total += count
    ti.loop_config(block_dim=1)
    for c in range(n_chunks):
        base = c * radix
        for i in range(c * chunk, c * chunk + ti.min(chunk, n - c * chunk)):
            k = src_keys[i]
            j = base + ti.cast((k >> sh) & mask, ti.i32)
            p = hist[j]
            hist[j] = p + 1
            dst_keys[p] = k
            if first:
                dst_idx[p] = i
            else:
                dst_idx[p] = src_idx[i]


@ti.func
def _bucket_pass(sk: ti.template(), si: ti.template(), dk: ti.template(), di: ti.template(),
                 s: ti.i32, e: ti.i32, sh: ti.u64, mask: ti.u64, hist: ti.template(),
                 h0: ti.i32, radix: ti.i32):
    # One stable counting-sort pass of entries s..e-1 by (key >> sh) & mask, into dk/di.
    for d in range(radix):
        hist[h0 + d] = 0
    for i in range(s, e):
        j = h0 + ti.cast((sk[i] >> sh) & mask, ti.i32)
        hist[j] = hist[j] + 1
    total = s
    for d in range(radix):
        count = hist[h0 + d]
        hist[h0 + d] = total
        total += count
    for i in range(s, e):
        k = sk[i]
        j = h0 + ti.cast((k >> sh) & mask, ti.i32)
        p = hist[j]
        hist[j] = p + 1
        dk[p] = k
        di[p] = si[i]


@ti.func
def _varying(keys: ti.template(), s: ti.i32, e: ti.i32) -> ti.u64:
    # The bits that differ between the keys s..e-1: OR ^ AND.
    o = ti.u64(0)
    a = ~ti.u64(0)
    for i in range(s, e):
        o |= keys[i]
        a &= keys[i]
    return o ^ a


@ti.func
def _low_bit(v: ti.u64) -> ti.i32:
    b = 0
    while (v >> ti.cast(b, ti.u64)) & ti.u64(1) == 0:
        b += 1
    return b


@ti.func
def _high_bit(v: ti.u64) -> ti.i32:
    b = 63
    while (v >> ti.cast(b, ti.u64)) & ti.u64(1) == 0:
        b -= 1
    return b


@ti.func
def _insert(sk: ti.template(), si: ti.template(), dk: ti.template(), di: ti.template(),
            s: ti.i32, e: ti.i32):
    # Stable insertion sort of entries s..e-1 of sk/si into dk/di (the same arrays allowed).
    for i in range(s, e):
        k = sk[i]
        x = si[i]
        j = i - 1
        while j >= s:
            if dk[j] <= k:
                break
            dk[j + 1] = dk[j]
            di[j + 1] = di[j]
            j -= 1
        dk[j + 1] = k
        di[j + 1] = x


@ti.func
def _lsd(sk: ti.template(), si: ti.template(), dk: ti.template(), di: ti.template(),
         s: ti.i32, e: ti.i32, max_bits: ti.i32, hist: ti.template(), h0: ti.i32):
    # Stable LSD sort of entries s..e-1 of sk/si by the bits that differ between them, in
    # passes of at most max_bits bits ping-ponging with dk/di; the result lands in dk/di.
    v = _varying(sk, s, e)
    flip = 0
    if v != 0:
        lo = _low_bit(v)
        hi = _high_bit(v)
        n_passes = (hi - lo + max_bits) // max_bits
        bits = (hi - lo + n_passes) // n_passes
        mask = (ti.u64(1) << ti.cast(bits, ti.u64)) - ti.u64(1)
        for p in range(n_passes):
            sh = ti.cast(lo + p * bits, ti.u64)
            if (v >> sh) & mask != 0:
                if flip == 0:
                    _bucket_pass(sk, si, dk, di, s, e, sh, mask, hist, h0, 1 << bits)
                else:
                    _bucket_pass(dk, di, sk, si, s, e, sh, mask, hist, h0, 1 << bits)
                flip = 1 - flip
    if flip == 0:
        for i in range(s, e):
            dk[i] = sk[i]
            di[i] = si[i]


@ti.kernel
def sort_buckets(
    bucket_end: i32_1d,
    max_bits: ti.i32,
    small: ti.i32,
    keys: u64_1d,
    idx: i32_1d,
    tmp_keys: u64_1d,
    tmp_idx: i32_1d,
    hist: i32_1d,
    order: idx_1d,
):
    """Sorts each bucket ``b`` (entries ``bucket_end[b-1] .. bucket_end[b]-1``, from 0) of
    ``keys`` by the full key, stably, carrying ``idx`` along, and writes ``order = idx``.

    Parallel over buckets (each bucket on one thread, in cache when it is small). A bucket of
    at most ``small`` entries is insertion-sorted; a larger one is split by its top (at most)
    8 differing bits into sub-buckets (one stable counting pass into ``tmp_keys``/``tmp_idx``),
    which are insertion-sorted back into ``keys``/``idx`` when small and else LSD-sorted by the
    bits that differ within them, in passes of at most ``max_bits`` (<= 8) bits. ``hist``:
    512 int32 per bucket. ``tmp_keys`` may share memory with ``order`` (a bucket's entries of
    ``order`` are written last)."""
    ti.loop_config(block_dim=1)
    for b in range(bucket_end.shape[0]):
        s = 0
        if b > 0:
            s = bucket_end[b - 1]
        e = bucket_end[b]
        h0 = b * 512
        if e - s <= small:
            _insert(keys, idx, keys, idx, s, e)
        else:
            v = _varying(keys, s, e)
            if v != 0:
                lo = _low_bit(v)
                hi = _high_bit(v)
                bits = ti.min(8, hi - lo + 1)
                sh = ti.cast(hi + 1 - bits, ti.u64)
                mask = (ti.u64(1) << ti.cast(bits, ti.u64)) - ti.u64(1)
                _bucket_pass(keys, idx, tmp_keys, tmp_idx, s, e, sh, mask, hist, h0, 1 << bits)
                # hist[h0 + d] is now the end of sub-bucket d
                ss = s
                for d in range(1 << bits):
                    se = hist[h0 + d]
                    if se - ss <= small:
                        _insert(tmp_keys, tmp_idx, keys, idx, ss, se)
                    else:
                        _lsd(tmp_keys, tmp_idx, keys, idx, ss, se, max_bits, hist, h0 + 256)
                    ss = se
        for i in range(s, e):
            order[i] = idx[i]

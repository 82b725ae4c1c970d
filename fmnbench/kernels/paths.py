"""Taichi kernels for sums of inverse shortest-path distances (graph efficiency).

Every kernel takes a graph in CSR form (``indptr``, ``indices`` as int32, ``weights`` as f64)
plus scratch arrays allocated by the caller from numpy, and writes, for each requested source
``s``, ``out[i] = sum over reachable v != s of 1 / d(s, v)``. Unreachable vertices contribute
nothing.

Parallelism: only the outermost loop of a Taichi kernel runs in parallel on the CPU, and the
CPU backend's adaptive block size hands out that loop in chunks of
(as measured with taichi 1.7.4) 512 or more iterations, so a loop over a few dozen slots runs on
one thread. Each kernel therefore owns
``n_slots`` rows of scratch memory and runs an outer loop of ``n_slots * STRIDE`` iterations of
which only iteration ``t * STRIDE`` does work: it processes, one after the other, the batches
``t, t + n_slots, ...`` of sources with scratch row ``t``. So each row is used by exactly one
iteration (no races whatever the chunking), while the chunking spreads the rows over threads.
Each per-source sum goes to its own entry of ``out`` (plain stores, no atomics), and the result
does not depend on how the work is spread.

Positive edge weights use :func:`dial_reuse_inverse_sums` (a bucket queue, label correcting, so
exact for any bucket width, started from the bounds given by the neighbours' rows) when the
ratio of the longest edge to the bucket width keeps the ring of buckets small, and
:func:`dijkstra_inverse_sums` (4-ary heap) otherwise. The hop metric uses bit-parallel BFS:
:func:`hop_half_totals` for the all-pairs total (it relabels the graph and builds the CSR itself,
in the same launch), :func:`msbfs_inverse_sums` per source.

Nothing here calls ``ti.init``: callers run :func:`fmnbench.core.runtime.ensure_init` first.
"""

import taichi as ti

from .types import f64_1d, i32_1d, i64_1d, u64_1d, u64_2d

#: Outer-loop iterations per scratch row (matches the CPU backend's minimum chunk of 512).
STRIDE = 512
#: u64 words per vertex in a bit-parallel BFS batch (4: measured fastest on the 1000-vertex
#: RGG(0.14); each neighbour index read serves 256 sources).
WORDS = 4
#: Sources per bit-parallel BFS batch.
BATCH = 64 * WORDS
#: u64 words per vertex in a batch of :func:`hop_half_totals` (8: one 64-byte vector per
#: vertex; measured on the 1000-vertex RGG(0.14): about 1.8x faster than 4 words, 2 words and
#: 16 words slower too: fewer, wider batches cut the per-vertex and per-level work).
HWORDS = 8
#: Sources per batch of :func:`hop_half_totals`.
HBATCH = 64 * HWORDS
#: A vertex's bits in :func:`hop_half_totals`: ``HWORDS`` u64 words in one vector.
hvec_2d = ti.types.ndarray(dtype=ti.types.vector(HWORDS, ti.u64), ndim=2)
#: Arity of the Dijkstra heap.
ARITY = 4



@ti.func
def _batch_bits(cnt: ti.i32, words: ti.template()):
    """The bit mask of a batch of ``cnt`` sources over ``words`` 64-bit words (bit s of word
    w set for source 64 w + s < cnt)."""
    zero = ti.u64(0)
    full = ti.Vector([zero] * words, dt=ti.u64)
    for w in ti.static(range(words)):
        c = ti.min(64, ti.max(0, cnt - 64 * w))
        if c == 64:
            full[w] = ~zero
        elif c > 0:
            full[w] = (ti.u64(1) << ti.u64(c)) - ti.u64(1)
    return full


@ti.kernel
def msbfs_inverse_sums(
    indptr: i32_1d,
    indices: i32_1d,
    sources: i32_1d,
    vis: u64_2d,
    front: u64_2d,
    nxt: u64_2d,
    out: f64_1d,
    per_source: ti.i32,
):
    """Hop metric: bit-parallel multi-source BFS, ``BATCH = 64 * WORDS`` sources per batch.

    Bit ``j`` of word ``w`` of ``vis[t, v * WORDS + w]`` says source ``base + 64 * w + j`` has
    reached ``v``; one BFS level costs one pass over the adjacency lists for all ``BATCH``
    sources of the batch (each neighbour index is read once for ``WORDS`` words; vertices
    already reached by every source of the batch are skipped). ``vis``, ``front``, ``nxt``:
    scratch of shape ``(n_slots, n * WORDS)``. ``out`` (shape ``(n_src,)``) is overwritten:
    with ``per_source != 0`` each entry is its source's sum; otherwise only the totals are
    needed and the whole batch's sum is stored in the entry of its first source (others 0),
    which is cheaper (popcount per word).
    """
    n_src = sources.shape[0]
    n_slots = vis.shape[0]
    n = vis.shape[1] // WORDS
    n_batches = (n_src + BATCH - 1) // BATCH
    one = ti.u64(1)
    zero = ti.u64(0)
    for it in range(n_slots * STRIDE):
        if it % STRIDE == 0:
            t = it // STRIDE
            b = t
            while b < n_batches:
                base = b * BATCH
                cnt = ti.min(BATCH, n_src - base)
                full = _batch_bits(cnt, WORDS)
                for q in range(n * WORDS):
                    vis[t, q] = zero
                    front[t, q] = zero
                for j in range(cnt):
                    s = sources[base + j]
                    q = s * WORDS + j // 64
                    bit = one << ti.u64(j % 64)
                    vis[t, q] = vis[t, q] | bit
                    front[t, q] = front[t, q] | bit
                    out[base + j] = 0.0
                total = 0.0
                d = 0
                active = 1
                while active != 0:
                    d += 1
                    inv = 1.0 / d
                    active = 0
                    level_count = 0
                    for v in range(n):
                        seen = ti.Vector([zero] * WORDS, dt=ti.u64)
                        done = 1
                        for w in ti.static(range(WORDS)):
                            seen[w] = vis[t, v * WORDS + w]
                            if seen[w] != full[w]:
                                done = 0
                        x = ti.Vector([zero] * WORDS, dt=ti.u64)
                        if done == 0:
                            acc = ti.Vector([zero] * WORDS, dt=ti.u64)
                            for k in range(indptr[v], indptr[v + 1]):
                                q = indices[k] * WORDS
                                for w in ti.static(range(WORDS)):
                                    acc[w] = acc[w] | front[t, q + w]
                            for w in ti.static(range(WORDS)):
                                x[w] = acc[w] & ~seen[w]
                        for w in ti.static(range(WORDS)):
                            xw = x[w]
                            nxt[t, v * WORDS + w] = xw
                            if xw != zero:
                                active = 1
                                vis[t, v * WORDS + w] = seen[w] | xw
                                if per_source != 0:
                                    while xw != zero:
                                        low = xw & (~xw + one)
                                        j = 64 * w + 63 - ti.cast(ti.math.clz(low), ti.i32)
                                        out[base + j] = out[base + j] + inv
                                        xw = xw ^ low
                                else:
                                    level_count += ti.cast(ti.math.popcnt(xw), ti.i32)
                    total += level_count * inv
                    for q in range(n * WORDS):
                        front[t, q] = nxt[t, q]
                if per_source == 0:
                    out[base] = total
                b += n_slots


@ti.func
def _heap_put(hkey: ti.template(), hvert: ti.template(), pos: ti.template(), o: ti.i32,
              j: ti.i32, key: ti.f64, v: ti.i32):
    """Put vertex v with ``key`` at index j of slot o's heap."""
    hkey[o + j] = key
    hvert[o + j] = v
    pos[o + v] = j


@ti.kernel
def dijkstra_inverse_sums(
    indptr: i32_1d,
    indices: i32_1d,
    weights: f64_1d,
    sources: i32_1d,
    dist: f64_1d,
    hkey: f64_1d,
    hvert: i32_1d,
    pos: i32_1d,
    n: ti.i32,
    out: f64_1d,
):
    """Positive edge weights: Dijkstra from each source with an indexed ``ARITY``-ary heap
    (decrease-key; keys stored next to the vertex ids so sifting reads contiguous memory).

    ``dist``, ``hkey`` (f64), ``hvert``, ``pos`` (i32): scratch of shape ``(n_slots, n)``;
    ``pos`` must be -1 everywhere on entry and is left that way; ``pos[o + v]`` is -1 (not in
    the heap) or the index in the heap. ``dist`` is reset to +inf per source; a settled vertex
    ``v`` has ``dist[v] <= d(u) < d(u) + w`` so relaxations never touch it again.
    """
    n_src = sources.shape[0]
    n_slots = dist.shape[0] // n
    for it in range(n_slots * STRIDE):
        if it % STRIDE == 0:
            t = it // STRIDE
            o = t * n
            i = t
            while i < n_src:
                s = sources[i]
                for v in range(n):
                    dist[o + v] = ti.math.inf
                acc = 0.0
                size = 1
                _heap_put(hkey, hvert, pos, o, 0, 0.0, s)
                dist[o + s] = 0.0
                while size > 0:
                    u = hvert[o + 0]
                    du = hkey[o + 0]
                    pos[o + u] = -1
                    size -= 1
                    if size > 0:
                        last = hvert[o + size]
                        kl = hkey[o + size]
                        j = 0
                        while True:
                            c0 = ARITY * j + 1
                            if c0 >= size:
                                break
                            c = c0
                            kc = hkey[o + c0]
                            for q in ti.static(range(1, ARITY)):
                                if c0 + q < size:
                                    kq = hkey[o + c0 + q]
                                    if kq < kc:
                                        c = c0 + q
                                        kc = kq
                            if kc < kl:
                                _heap_put(hkey, hvert, pos, o, j, kc, hvert[o + c])
                                j = c
                            else:
                                break
                        _heap_put(hkey, hvert, pos, o, j, kl, last)
                    if du > 0.0:
                        acc += 1.0 / du
                    for k in range(indptr[u], indptr[u + 1]):
                        v = indices[k]
                        nd = du + weights[k]
                        if nd < dist[o + v]:
                            dist[o + v] = nd
                            j = pos[o + v]
                            if j < 0:
                                j = size
                                size += 1
                            while j > 0:
                                p = (j - 1) // ARITY
                                kp = hkey[o + p]
                                if kp > nd:
                                    _heap_put(hkey, hvert, pos, o, j, kp, hvert[o + p])
                                    j = p
                                else:
                                    break
                            _heap_put(hkey, hvert, pos, o, j, nd, v)
                out[i] = acc
                i += n_slots


@ti.kernel
def dial_reuse_inverse_sums(
    indptr: i32_1d,
    indices: i32_1d,
    weights: f64_1d,
    sources: i32_1d,
    start: i32_1d,
    owner: i32_1d,
    order: i32_1d,
    rows: f64_1d,
    n_rows: ti.i32,
    dist: f64_1d,
    nxt: i32_1d,
    prv: i32_1d,
    bits: u64_1d,
    cand: i32_1d,
    n: ti.i32,
    nb: ti.i32,
    inv_delta: ti.f64,
    out: f64_1d,
):
    """Positive edge weights: shortest paths from each source, reusing the distance rows of
    the source's neighbours computed before it.

    Slot ``t`` processes, one after the other, ``sources[start[t]:start[t + 1]]`` and keeps
    the distance rows of its last ``n_rows`` sources in ``rows`` (a ring; the ``j``-th
    source's row at ring entry ``j % n_rows``). Vertex ``x`` is the ``order[x]``-th source of
    slot ``owner[x]`` (``owner = -1``: not a source). For source ``s``, let ``X`` be its
    neighbours whose rows this slot holds; every ``U(v) = min over x in X of w(s, x) + d(x, v)``
    is the length of a path, so ``d(s, v) <= U(v)``. The search starts from those upper bounds
    and queues a vertex only when a relaxation lowers its label below them: if
    ``d(s, v) < U(v)``, the predecessor ``y`` of ``v`` on a shortest path has ``d(s, y) < U(y)``
    (as ``U(v) <= U(y) + w(y, v)``), so the vertices below their bounds form a subtree of a
    shortest-path tree rooted at ``s`` that the search reaches; the others keep ``U = d``.
    With every neighbour in ``X`` nothing is queued but ``s``; with none this is a plain
    search. Rounding: every label is a sum of the weights along one path, so it is within a
    relative ``hops * eps`` of that path's length whatever order the sums were formed in.

    The queue (Dial / delta-stepping, exact for any bucket width): bucket ``b`` holds queued
    vertices with ``floor(dist * inv_delta) == b`` (or ``b`` itself when that is lower: an edge
    shorter than the width ``delta = 1 / inv_delta`` can land in the bucket being processed).
    Buckets are processed in increasing order, each first-in first-out until empty; a
    relaxation that lowers a label queues the vertex (again, if it was processed: label
    correcting), and the search ends when nothing is queued, so the result is exact whatever
    the width: the width only sets how often a vertex is processed twice against how many
    buckets there are. A relaxation from bucket ``b`` lands at most ``max_weight / delta + 1``
    buckets ahead, so the buckets live in a ring of ``nb`` (a power of two >= 64 above that)
    circular doubly linked lists: sentinel nodes ``n .. n + nb - 1`` in ``nxt`` / ``prv``, an
    unqueued vertex is a self-loop. ``bits`` has one bit per bucket telling which may be
    non-empty; the next bucket is found by scanning it. Rows are scanned without branches
    (the improved neighbours are compacted into ``cand``, then queued).

    The lists are initialised once per slot (the queue is empty between searches). The sum
    of ``1 / d`` runs without branches (``1 / inf = 0``; the source's own label is set to inf
    for it) in four partial sums, in vertex order.

    Scratch per slot: ``dist`` (``n``), ``nxt`` / ``prv`` (``n + nb``), ``bits``
    (``nb / 64``), ``cand`` (at least the maximum degree), ``rows`` (``n_rows * n``, with
    ``n_rows >= 1``); none needs initialising. Writes ``out[i] = sum over reachable v != s of
    1 / d(s, v)``, ``s = sources[i]``, for every position ``i``.
    """
    n_slots = start.shape[0] - 1
    nw = nb // 64
    mask = nb - 1
    ccap = cand.shape[0] // n_slots
    one = ti.u64(1)
    zero = ti.u64(0)
    for it in range(n_slots * STRIDE):
        if it % STRIDE == 0:
            t = it // STRIDE
            o = t * n
            ol = t * (n + nb)
            ob = t * nw
            oc = t * ccap
            orow = t * n_rows
            # the queue is empty between searches: every node a self-loop
            for v in range(n + nb):
                nxt[ol + v] = v
                prv[ol + v] = v
            for i in range(start[t], start[t + 1]):
                s = sources[i]
                j_s = i - start[t]
                # neighbours whose rows this slot holds (their CSR positions, into cand)
                na = 0
                for k in range(indptr[s], indptr[s + 1]):
                    x = indices[k]
                    jx = order[x]
                    if owner[x] == t and jx < j_s and jx >= j_s - n_rows:
                        cand[oc + na] = k
                        na += 1
                # dist = min over them of w(s, x) + d(x, .), two rows per pass
                if na == 0:
                    for v in range(n):
                        dist[o + v] = ti.math.inf
                else:
                    k0 = cand[oc]
                    k1 = cand[oc + ti.min(1, na - 1)]
                    w0 = weights[k0]
                    w1 = weights[k1]
                    r0 = (orow + order[indices[k0]] % n_rows) * n
                    r1 = (orow + order[indices[k1]] % n_rows) * n
                    for v in range(n):
                        dist[o + v] = ti.min(w0 + rows[r0 + v], w1 + rows[r1 + v])
                    for h in range(1, (na + 1) // 2):
                        k0 = cand[oc + 2 * h]
                        k1 = cand[oc + ti.min(2 * h + 1, na - 1)]
                        w0 = weights[k0]
                        w1 = weights[k1]
                        r0 = (orow + order[indices[k0]] % n_rows) * n
                        r1 = (orow + order[indices[k1]] % n_rows) * n
                        for v in range(n):
                            dist[o + v] = ti.min(
                                dist[o + v], ti.min(w0 + rows[r0 + v], w1 + rows[r1 + v])
                            )
                for q in range(nw):
                    bits[ob + q] = zero
                dist[o + s] = 0.0
                nxt[ol + n] = s
                prv[ol + n] = s
                nxt[ol + s] = n
                prv[ol + s] = n
                b = ti.i64(0)
                live = 1
                while live > 0:
                    sb = n + ti.cast(b & mask, ti.i32)
                    u = nxt[ol + sb]
                    while u >= n:
                        cur = b + 1
                        k = ti.i64(0)
                        while True:
                            p = ti.cast((cur + k) & mask, ti.i32)
                            off = p & 63
                            word = bits[ob + (p >> 6)] >> ti.cast(off, ti.u64)
                            if word != zero:
                                low = word & (~word + one)
                                k += 63 - ti.cast(ti.math.clz(low), ti.i64)
                                break
                            k += 64 - off
                        b = cur + k
                        p = ti.cast(b & mask, ti.i32)
                        wq = ob + (p >> 6)
                        bits[wq] = bits[wq] & ~(one << ti.cast(p & 63, ti.u64))
                        sb = n + p
                        u = nxt[ol + sb]
                    c = nxt[ol + u]
                    nxt[ol + sb] = c
                    prv[ol + c] = sb
                    nxt[ol + u] = u
                    prv[ol + u] = u
                    live -= 1
                    du = dist[o + u]
                    mm = 0
                    for k in range(indptr[u], indptr[u + 1]):
                        x = indices[k]
                        nd = du + weights[k]
                        dx = dist[o + x]
                        better = nd < dx
                        dist[o + x] = ti.select(better, nd, dx)
                        cand[oc + mm] = x
                        mm += ti.cast(better, ti.i32)
                    for jj in range(mm):
                        x = cand[oc + jj]
                        bx = ti.max(ti.cast(dist[o + x] * inv_delta, ti.i64), b)
                        q = ti.cast(bx & mask, ti.i32)
                        a = prv[ol + x]
                        c = nxt[ol + x]
                        live += ti.cast(c == x, ti.i32)
                        nxt[ol + a] = c
                        prv[ol + c] = a
                        sq = n + q
                        tail = prv[ol + sq]
                        nxt[ol + tail] = x
                        prv[ol + x] = tail
                        nxt[ol + x] = sq
                        prv[ol + sq] = x
                        wq = ob + (q >> 6)
                        bits[wq] = bits[wq] | (ti.cast(bx > b, ti.u64) << ti.cast(q & 63, ti.u64))
                # the sum without branches: 1 / inf = 0 for unreached vertices and for s (its
                # label set to inf for the sum); four partial sums in a fixed order
                ro = (orow + j_s % n_rows) * n
                dist[o + s] = ti.math.inf
                part = ti.Vector([0.0, 0.0, 0.0, 0.0], dt=ti.f64)
                n4 = n // 4
                for h in range(n4):
                    for q in ti.static(range(4)):
                        dv = dist[o + 4 * h + q]
                        rows[ro + 4 * h + q] = dv
                        part[q] += 1.0 / dv
                for v in range(4 * n4, n):
                    dv = dist[o + v]
                    rows[ro + v] = dv
                    part[0] += 1.0 / dv
                rows[ro + s] = 0.0
                out[i] = (part[0] + part[1]) + (part[2] + part[3])


#: Bits per coordinate of the Morton keys of :func:`hop_half_totals` (2 * 15 = 30-bit keys, so
#: they fit a non-negative i32).
KEY_BITS = 15
#: Bits per pass of the radix sort of the Morton keys (3 passes cover the 30 bits).
RADIX_BITS = 10
#: Never (an activation level above any BFS depth).
NEVER = 2**30


def hop_work_size(n: int, m: int, n_slots: int) -> int:
    """Length of the i32 ``work`` array of :func:`hop_half_totals` for ``n`` vertices, ``m``
    edges and ``n_slots`` scratch rows (see its layout)."""
    return 5 * n + 1 + (1 << RADIX_BITS) + 2 * m + 2 * n * n_slots


@ti.func
def _spread15(x):
    """The low 15 bits of ``x`` (i32) with a zero bit inserted above each (Morton)."""
    v = x & 0x7FFF
    v = (v | (v << 8)) & 0x00FF00FF
    v = (v | (v << 4)) & 0x0F0F0F0F
    v = (v | (v << 2)) & 0x33333333
    return (v | (v << 1)) & 0x55555555


@ti.kernel
def hop_half_totals(data: i64_1d, work: i32_1d, vis: hvec_2d, out: f64_1d):
    """Hop metric, all ``n`` vertices as sources, totals only, from the graph itself: relabels
    the vertices along a Morton curve, builds the CSR adjacency of the relabelled graph and
    runs a bit-parallel multi-source BFS that counts every unordered pair once. One launch
    with four arrays (each ndarray argument costs a launch about 20 us).

    ``data`` (i64, read only): ``2 * n`` words of the points' float64 bits (x0, y0, x1, ...)
    then ``2 * m`` edge endpoints (i0, j0, i1, ...), old labels. ``vis`` (shape
    ``(n_slots, 2 * n)``, ``HWORDS`` u64 per entry) and ``work`` (i32, length
    :func:`hop_work_size`): scratch, no initialisation needed. ``work`` holds, in order:
    ``lab`` (n: new label of each old vertex), ``key`` and ``ord`` (n each: Morton keys and the
    radix sort's order), ``tmp`` (n), ``cnt`` (``2 ** RADIX_BITS``), ``indptr`` (n + 1),
    ``indices`` (2m), ``state`` (``n_slots * 2n``). ``out[b]`` (``b`` below the number of
    batches) gets batch ``b``'s weighted sum of ``1 / d``; ``out[:n_batches].sum()`` is the
    sum over ordered pairs. Nothing else of ``out`` is written.

    Relabelling (serial; the result does not depend on it, only the speed: spatially near
    vertices are near in memory and a batch of sources is spatially compact): the points'
    bounding box is cut into ``2 ** KEY_BITS`` cells a side, a vertex's key interleaves its
    cell's coordinates, and a stable LSD radix sort of the keys gives the new order (identity
    when a coordinate is not finite). The CSR rows are filled by a counting sort (a row's
    neighbours in increasing old edge order, irrelevant to the BFS).

    BFS: batch ``b`` has the sources ``base = b * HBATCH .. base + cnt - 1`` (new labels). Its
    BFS counts the targets ``v >= base`` only: ``v`` in the batch once per ordered pair, later
    vertices twice (the pair's other order); pairs with earlier vertices are counted by their
    batches. The BFS stops once every counted target is reached by every source of the batch
    (or nothing new is reached). Level ``L`` computes
    ``vis_L[v] = vis_{L-1}[v] | OR over neighbours y of vis_{L-1}[y]`` (sources that reach a
    neighbour within ``L - 1`` hops reach ``v`` within ``L``), the two halves of ``vis[t]``
    alternating; one ``HWORDS``-word vector per vertex, so a neighbour costs one index and
    ``HWORDS`` loads from one address. ``state[t, v]``: 0 unreached (its buffers hold 0),
    1 reached, 2 reached by every source of the batch in the newest buffer, 3 in both (no
    longer touched); ``state[t, n + v]``: the first level at which an unreached ``v`` can be
    reached (one more than the level its first neighbour was reached at; set by that
    neighbour), so unreached vertices cost nothing until then.
    """
    n_slots = vis.shape[0]
    n = vis.shape[1] // 2
    m = (data.shape[0] - 2 * n) // 2
    nbk = 1 << RADIX_BITS
    o_key = n
    o_ord = 2 * n
    o_tmp = 3 * n
    o_cnt = 4 * n
    o_ptr = o_cnt + nbk
    o_idx = o_ptr + n + 1
    o_st = o_idx + 2 * m
    # ---- relabelling: Morton keys, stable LSD radix sort (serial) ----
    ti.loop_config(serialize=True)
    for _ in range(1):
        finite = 1
        lo_x = ti.math.inf
        lo_y = ti.math.inf
        hi_x = -ti.math.inf
        hi_y = -ti.math.inf
        for v in range(n):
            x = ti.bit_cast(data[2 * v], ti.f64)
            y = ti.bit_cast(data[2 * v + 1], ti.f64)
            if not (ti.abs(x) < ti.math.inf and ti.abs(y) < ti.math.inf):  # also NaN
                finite = 0
            lo_x = ti.min(lo_x, x)
            lo_y = ti.min(lo_y, y)
            hi_x = ti.max(hi_x, x)
            hi_y = ti.max(hi_y, y)
        span = ti.max(hi_x - lo_x, hi_y - lo_y)
        top = ti.cast((1 << KEY_BITS) - 1, ti.f64)
        scale = 0.0
        if finite == 1 and span > 0.0:
            scale = top / span
        for v in range(n):
            k = 0
            if scale > 0.0:
                qx = ti.cast(ti.min((ti.bit_cast(data[2 * v], ti.f64) - lo_x) * scale, top), ti.i32)
                qy = ti.cast(
                    ti.min((ti.bit_cast(data[2 * v + 1], ti.f64) - lo_y) * scale, top), ti.i32
                )
                k = _spread15(qx) | (_spread15(qy) << 1)
            work[o_key + v] = k
            work[o_ord + v] = v
        for p in range(3):
            src_o = o_ord + (p % 2) * n
            dst_o = o_tmp - (p % 2) * n
            shift = p * RADIX_BITS
            for c in range(nbk):
                work[o_cnt + c] = 0
            for i in range(n):
                c = (work[o_key + work[src_o + i]] >> shift) & (nbk - 1)
                work[o_cnt + c] += 1
            run = 0
            for c in range(nbk):
                here = work[o_cnt + c]
                work[o_cnt + c] = run
                run += here
            for i in range(n):
                v = work[src_o + i]
                c = (work[o_key + v] >> shift) & (nbk - 1)
                work[dst_o + work[o_cnt + c]] = v
                work[o_cnt + c] += 1
        for i in range(n):
            work[work[o_tmp + i]] = i  # lab[old] = new (3 passes: the order ends in tmp)
        # ---- CSR of the relabelled graph: counting sort of the 2m directed edges ----
        for v in range(n + 1):
            work[o_ptr + v] = 0
        for e in range(m):
            a = work[ti.cast(data[2 * n + 2 * e], ti.i32)]
            b = work[ti.cast(data[2 * n + 2 * e + 1], ti.i32)]
            work[o_ptr + a + 1] += 1
            work[o_ptr + b + 1] += 1
        for v in range(n):
            work[o_ptr + v + 1] += work[o_ptr + v]
        for v in range(n):
            work[o_tmp + v] = work[o_ptr + v]  # fill position of each row
        for e in range(m):
            a = work[ti.cast(data[2 * n + 2 * e], ti.i32)]
            b = work[ti.cast(data[2 * n + 2 * e + 1], ti.i32)]
            work[o_idx + work[o_tmp + a]] = b
            work[o_tmp + a] += 1
            work[o_idx + work[o_tmp + b]] = a
            work[o_tmp + b] += 1
    # ---- the BFS batches, one scratch row per slot (see the module docstring) ----
    n_batches = (n + HBATCH - 1) // HBATCH
    one = ti.u64(1)
    zero = ti.u64(0)
    zv = ti.Vector([zero] * HWORDS, dt=ti.u64)
    for it in range(n_slots * STRIDE):
        if it % STRIDE == 0:
            t = it // STRIDE
            so = o_st + t * 2 * n  # state[t, .]; activation levels at so + n
            b = t
            while b < n_batches:
                base = b * HBATCH
                cnt = ti.min(HBATCH, n - base)
                full = _batch_bits(cnt, HWORDS)
                for q in range(2 * n):
                    vis[t, q] = zv
                for v in range(n):
                    work[so + v] = 0
                    work[so + n + v] = NEVER
                for j in range(cnt):
                    s = base + j
                    x = zv
                    x[j // 64] = one << ti.u64(j % 64)
                    vis[t, s] = x
                    vis[t, n + s] = x
                    work[so + s] = 1
                for j in range(cnt):
                    s = base + j
                    for k in range(work[o_ptr + s], work[o_ptr + s + 1]):
                        work[so + n + work[o_idx + k]] = 1
                remaining = n - base  # counted targets not yet reached by every source
                if cnt == 1:  # a lone source: reached by all at level 0
                    work[so + base] = 3
                    remaining -= 1
                total = 0.0
                d = 0
                active = 1
                while active != 0 and remaining > 0:
                    d += 1
                    inv = 1.0 / d
                    rd = ((d - 1) % 2) * n  # buffer of level d - 1
                    wr = (d % 2) * n  # buffer of level d
                    active = 0
                    level = 0.0
                    for v in range(n):
                        st = work[so + v]
                        if st == 3:
                            continue
                        if st == 2:
                            vis[t, wr + v] = vis[t, rd + v]
                            work[so + v] = 3
                            continue
                        if st == 0 and work[so + n + v] > d:
                            continue
                        old = vis[t, rd + v]
                        acc = old
                        for k in range(work[o_ptr + v], work[o_ptr + v + 1]):
                            acc |= vis[t, rd + work[o_idx + k]]
                        vis[t, wr + v] = acc
                        cntv = 0
                        done = 1
                        for w in ti.static(range(HWORDS)):
                            cntv += ti.cast(ti.math.popcnt(acc[w] ^ old[w]), ti.i32)
                            if acc[w] != full[w]:
                                done = 0
                        if cntv > 0:
                            active = 1
                            if st == 0:  # first reached: its neighbours can be next level
                                work[so + v] = 1
                                for k in range(work[o_ptr + v], work[o_ptr + v + 1]):
                                    u = work[o_idx + k]
                                    if work[so + n + u] == NEVER:
                                        work[so + n + u] = d + 1
                            if v >= base:
                                level += cntv * (1.0 if v < base + cnt else 2.0)
                        if done == 1:
                            work[so + v] = 2
                            if v >= base:
                                remaining -= 1
                    total += level * inv
                out[b] = total
                b += n_slots

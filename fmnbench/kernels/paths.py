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

Positive edge weights use :func:`dial_inverse_sums` (a bucket queue, label correcting, so exact
for any bucket width) when the ratio of the longest edge to the bucket width keeps the ring of
buckets small, and :func:`dijkstra_inverse_sums` (4-ary heap) otherwise.

Nothing here calls ``ti.init``: callers run :func:`fmnbench.runtime.ensure_init` first.
"""

import taichi as ti

from .types import f64_1d, i32_1d, u64_1d, u64_2d

#: Outer-loop iterations per scratch row (matches the CPU backend's minimum chunk of 512).
STRIDE = 512
#: u64 words per vertex in a bit-parallel BFS batch (4: measured fastest on the 1000-vertex
#: RGG(0.14); each neighbour index read serves 256 sources).
WORDS = 4
#: Sources per bit-parallel BFS batch.
BATCH = 64 * WORDS
#: Arity of the Dijkstra heap.
ARITY = 4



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
                full = ti.Vector([zero] * WORDS, dt=ti.u64)
                for w in ti.static(range(WORDS)):
                    c = ti.min(64, ti.max(0, cnt - 64 * w))
                    if c == 64:
                        full[w] = ~zero
                    elif c > 0:
                        full[w] = (one << ti.u64(c)) - one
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
def dial_inverse_sums(
    indptr: i32_1d,
    indices: i32_1d,
    weights: f64_1d,
    sources: i32_1d,
    dist: f64_1d,
    nxt: i32_1d,
    prv: i32_1d,
    bits: u64_1d,
    cand: i32_1d,
    n: ti.i32,
    nb: ti.i32,
    inv_delta: ti.f64,
    dpos: i32_1d,
    dlist: i32_1d,
    n_d: ti.i32,
    dd: f64_1d,
    rank: i32_1d,
    need: i32_1d,
    out: f64_1d,
):
    """Positive edge weights: shortest paths from each source with a bucket queue (Dial /
    delta-stepping), exact for any bucket width.

    Bucket ``b`` holds queued vertices with ``floor(dist * inv_delta) == b`` (or ``b`` itself
    when that is lower: an edge shorter than the width ``delta = 1 / inv_delta`` can land in
    the bucket being processed). Buckets are processed in increasing order, each first-in
    first-out until empty; a processed vertex stores ``-dist``, and a relaxation that lowers
    ``|dist|`` queues the vertex again (label correcting), so the result is exact whatever the
    width: the width only sets how often that happens (with ``delta`` at most the shortest edge
    it never does) against how many buckets there are. A relaxation from bucket ``b`` lands at
    most ``max_weight / delta + 1`` buckets ahead, so the buckets live in a ring of ``nb`` (a
    power of two above that) circular doubly linked lists: sentinel nodes ``n .. n + nb - 1``
    in ``nxt`` / ``prv``, an unqueued vertex is a self-loop (unlinking it is a no-op). ``bits``
    has one bit per bucket telling which may be non-empty; the next bucket is found by scanning
    it. Rows are scanned without branches (the improved neighbours are compacted into
    ``cand``, then queued): faster than branching per edge (measured). The sum of ``1 / d`` is
    taken at the end, in vertex order.

    Scratch, per slot ``t``: ``dist`` (f64, ``n``), ``nxt`` / ``prv`` (i32, ``n + nb``),
    ``bits`` (u64, ``nb / 64``), ``cand`` (i32, at least the maximum degree); all are
    (re)initialised here. Writes ``out[i]`` for every source ``i``.

    Skipped sources (``n_d > 0``): ``dlist[:n_d]`` is an independent set ``D`` of vertices that
    are not sources, ``dpos[v]`` the index of ``v`` in it (-1 outside). Each source ``t`` then
    also adds ``sum over s in D of 1 / d(t, s)`` to ``out[i]`` (by symmetry, ``D``'s rows
    restricted to the sources), and for each neighbour ``s = dlist[j]`` of ``t`` lowers
    ``dd[j * n_d + k]`` to ``w(t, s) + d(t, dlist[k])`` (``atomic_min``: the result does not
    depend on the order). All neighbours of a vertex of ``D`` are sources, so on return
    ``dd[j * n_d + k]`` is ``d(dlist[j], dlist[k])`` for ``j != k`` (``inf`` if unreachable;
    ``dd`` must be ``inf`` on entry), which completes the rows of ``D``.

    Half rows (``need[i] >= 0``, with ``n_d == 0``): source ``i`` only sums over the vertices
    ``v`` with ``rank[v] < rank[s]`` (each unordered pair is then counted once, by the endpoint
    of higher rank), and its search stops at the first empty bucket after all of them are
    processed (processed vertices are final once their bucket has emptied: later relaxations
    start from larger distances; one queued again counts as unprocessed until processed
    again). ``need[i]`` must be the number of such vertices reachable from ``s``;
    ``need[i] = -1``: full rows.
    """
    n_src = sources.shape[0]
    n_slots = dist.shape[0] // n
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
            i = t
            while i < n_src:
                s = sources[i]
                for v in range(n):
                    dist[o + v] = ti.math.inf
                    nxt[ol + v] = v
                    prv[ol + v] = v
                for q in range(nb):
                    nxt[ol + n + q] = n + q
                    prv[ol + n + q] = n + q
                for q in range(nw):
                    bits[ob + q] = zero
                dist[o + s] = 0.0  # the source, alone in bucket 0
                nxt[ol + n] = s
                prv[ol + n] = s
                nxt[ol + s] = n
                prv[ol + s] = n
                live = 1  # queued vertices
                b = ti.i64(0)  # bucket being processed
                left = need[i]
                half = left >= 0
                rs = rank[s]
                while True:
                    sb = n + ti.cast(b & mask, ti.i32)
                    u = nxt[ol + sb]
                    if u >= n:  # bucket b is empty: find the next non-empty one
                        if live == 0 or (half and left == 0):
                            break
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
                            u = nxt[ol + sb]  # the sentinel again if the bucket emptied
                    # pop u, the front of bucket b
                    c = nxt[ol + u]
                    nxt[ol + sb] = c
                    prv[ol + c] = sb
                    nxt[ol + u] = u
                    prv[ol + u] = u
                    du = dist[o + u]
                    dist[o + u] = -du
                    live -= 1
                    if half and rank[u] < rs:
                        left -= 1
                    # relax u's row, then queue the improved neighbours at the back of their
                    # buckets
                    mm = 0
                    for k in range(indptr[u], indptr[u + 1]):
                        x = indices[k]
                        nd = du + weights[k]
                        dx = dist[o + x]
                        better = nd < ti.abs(dx)
                        dist[o + x] = ti.select(better, nd, dx)
                        cand[oc + mm] = ti.select(dx < 0.0, ~x, x)  # ~x: x was processed
                        mm += ti.cast(better, ti.i32)
                    for j in range(mm):
                        x = cand[oc + j]
                        if x < 0:  # a processed vertex queued again
                            x = ~x
                            if half and rank[x] < rs:
                                left += 1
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
                # processed vertices hold -d (< 0 off the source); unreached ones +inf
                acc = 0.0
                if need[i] < 0:
                    for v in range(n):
                        dv = dist[o + v]
                        if dv < 0.0:
                            acc -= 1.0 / dv
                else:
                    for v in range(n):
                        dv = dist[o + v]
                        if dv < 0.0 and rank[v] < rs:
                            acc -= 1.0 / dv
                if n_d > 0:
                    for j in range(n_d):
                        dj = dist[o + dlist[j]]
                        if dj < 0.0:
                            acc -= 1.0 / dj
                    for k in range(indptr[s], indptr[s + 1]):
                        jx = dpos[indices[k]]
                        if jx >= 0:
                            wx = weights[k]
                            row = jx * n_d
                            for j in range(n_d):
                                dj = dist[o + dlist[j]]
                                if dj < 0.0:
                                    ti.atomic_min(dd[row + j], wx - dj)
                out[i] = acc
                i += n_slots


@ti.kernel
def greedy_independent_set(indptr: i32_1d, indices: i32_1d, order: i32_1d, state: i32_1d):
    """Greedy independent set, serial: visits ``order`` and takes every vertex none of whose
    neighbours was taken. ``state`` (0 on entry) ends 1 for taken vertices, 2 for blocked ones,
    0 for vertices not in ``order``."""
    ti.loop_config(serialize=True)
    for r in range(order.shape[0]):
        v = order[r]
        if state[v] == 0:
            state[v] = 1
            for k in range(indptr[v], indptr[v + 1]):
                x = indices[k]
                if state[x] == 0:
                    state[x] = 2

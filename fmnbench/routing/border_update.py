"""Incremental exit tables after inter-domain link failures (``domain_metric="border"``).

:func:`fmnbench.routing.border_tables.border_tables` rebuilds the border graph over all N + K
nodes and runs K Dijkstras whenever a link between domains fails. :class:`BorderBase` keeps,
from the state with every link up, the *compact* border graph (CSR over the B border robots
and the K virtual nodes v_T, built once), its distance matrix D (B + K, K) (D(y, T) - 1 =
Dist(y, T)), which of its arcs are *tight* for each column and the exit tables; after a set
of failures it recomputes only the entries that can change and the exit tables that read
them. The result is identical, bit for bit, to the from-scratch path (tested; the
from-scratch path stays as the oracle).

**Why only tight arcs matter.** Dijkstra in floating point with positive weights computes
the unique solution of d(v_T) = 0, d(v) = min over arcs u→v of fl(d(u) + w(u, v)) (fl: the
rounded sum; it is monotone and fl(d + w) > d for w ≥ 1, so the vertex order of the scan
does not matter). Call u→v tight for T when fl(d(u) + w) == d(v) < inf (on D itself: Dist =
D - 1 is rounded once more, so Dist(x, T) + 1 == Dist(y, T) can miss a tight link). Removing
arcs can only raise d. If every vertex v ≠ v_T with d(v) < inf keeps a tight in-arc from a
vertex that keeps its value, the old d still solves the equations of the smaller graph, so
it is *the* solution: a column whose removed arcs are all non-tight (for a link (x, y):
neither d(x) + 1 == d(y) nor the reverse) is reused bit for bit, and inside a column only
the vertices that lose all their tight in-arcs (directly, or through a vertex that did) are
*invalid* and recomputed: each from its best arc from a valid one, relaxed over the arcs
among invalid vertices until nothing changes (the same fixed point, so the same values);
beyond ``max_invalid`` invalid entries, the columns hit are recomputed whole by Dijkstra on
the compact graph less the failed arcs. A border robot whose last inter-domain link failed
leaves the border graph (as in the from-scratch build) with all its arcs; removing it
changes no other distance (hop distances obey the triangle inequality, and so does the mean
m_T).

**Exit tables.** Distances only grow, so a robot whose chosen exit towards T is live and
whose far end y kept D(y, T) keeps that exit and its cost (every other exit only got longer,
and the live exits are the old ones less the failed, a sorted subsequence: the first of the
ties stays first). Only the entries that chose a failed exit or one whose far end's D changed
(found through a "who chose what" index) are recomputed; the other entries keep their exit,
renumbered; a domain with none of either keeps its arrays. When most distances moved (many
links down at once) every table is rebuilt from D, as from scratch.

Measured, loaded (2 shared cores, load average 2.6-3.4; ``python bench/bench_border_update.py
--links 200 --sets 3``: 1000 scenario robots, domains of <= 50, F = 1, 2, the five families;
CPU time): one failed inter-domain link 0.57-0.73 ms median (p90 1.0-3.0 ms, 65-90 % within
1 ms) against 10.7-33.6 ms for the rebuild; a link that carries many shortest paths
invalidates hundreds of entries, whose invalidation and relaxation go in rounds, and moves
many domains' choices: those take 1-13 ms. A whole failure set of the routing study (88-242
links at once) moves 20-50 % of D: 7-28 ms against 8-33 ms rebuilt. More in the README's
routing section.
"""

from __future__ import annotations

import time

import numpy as np

from .border_tables import BorderTables, exit_costs, live_exits

__all__ = ["BorderBase", "border_base"]


def _ranges(indptr: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(positions, owner) of the CSR entries of ``rows``: every j in indptr[r]:indptr[r + 1],
    with the index into ``rows`` it came from."""
    lo = indptr[rows]
    n = indptr[rows + 1] - lo
    owner = np.repeat(np.arange(rows.size), n)
    return np.repeat(lo - np.cumsum(n) + n, n) + np.arange(owner.size), owner


def _distinct(keys: np.ndarray, size: int) -> np.ndarray:
    """The distinct values of ``keys`` (integers in 0..size-1), sorted; through a mask when
    they are many."""
    if keys.size < 4096:
        return np.unique(keys)
    mask = np.zeros(size, bool)
    mask[keys] = True
    return np.flatnonzero(mask)


def _cat(parts: list, dtype) -> np.ndarray:
    return np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype)


class BorderBase:
    """The border graph with every inter-domain link up, kept for incremental updates (module
    docstring); :meth:`tables` gives a failure set's :class:`BorderTables`."""

    def __init__(self, wa, max_invalid: int = 2000):
        import scipy.sparse as sp
        from scipy.sparse.csgraph import dijkstra

        t0 = time.perf_counter()
        self.wa = wa
        N, K = wa.graph.n_nodes, len(wa)
        self.K = K
        self.exits = live_exits(wa, wa.cross)
        # the link index (into wa.graph.edges) of every exit, in exit order
        self.exit_link = [np.array([wa.index[(min(x, y), max(x, y))] for x, y in ex.tolist()],
                                   np.int64) for ex in self.exits]
        border = np.unique(np.concatenate([ex[:, 0] for ex in self.exits] +
                                          [np.zeros(0, np.int64)]))
        B = border.size
        self.border, self.B = border, B
        pos = np.full(N, -1, np.int64)
        pos[border] = np.arange(B)
        self.pos = pos
        tail, head, w, link = [], [], [], []
        for a, ex in enumerate(self.exits):
            if not len(ex):
                continue
            tail.append(pos[ex[:, 0]])
            head.append(pos[ex[:, 1]])
            w.append(np.ones(len(ex)))
            link.append(self.exit_link[a])
            b = np.unique(ex[:, 0])
            lb = wa.local[b]
            h = wa.tables[a].hops[np.ix_(lb, lb)]
            i, j = np.nonzero(np.isfinite(h) & (h > 0))
            tail.append(pos[b[i]])
            head.append(pos[b[j]])
            w.append(h[i, j])
            link.append(np.full(i.size, -1, np.int64))
            # v_T -> y' of weight 1 + m_T(y') (border_tables._border_distances)
            hb = wa.tables[a].hops[lb]
            m = np.nanmean(np.where(np.isfinite(hb), hb, np.nan), axis=1)
            tail.append(np.full(b.size, B + a))
            head.append(pos[b])
            w.append(1.0 + m)
            link.append(np.full(b.size, -1, np.int64))
        tail, head = _cat(tail, np.int64), _cat(head, np.int64)
        w, link = _cat(w, float), _cat(link, np.int64)
        order = np.lexsort((head, tail))  # arc index = CSR position
        self.tail, self.head, self.w, self.link = tail[order], head[order], w[order], link[order]
        V = B + K
        self.indptr = np.searchsorted(self.tail, np.arange(V + 1))
        self.in_order = np.argsort(self.head, kind="stable")
        self.in_indptr = np.searchsorted(self.head[self.in_order], np.arange(V + 1))
        self.cross_deg = np.bincount(self.tail[self.link >= 0], minlength=V)
        D = np.full((V, K), np.inf)
        have = np.flatnonzero([len(ex) > 0 for ex in self.exits])
        if have.size:
            M = sp.csr_matrix((self.w, (self.tail, self.head)), shape=(V, V))
            D[:, have] = dijkstra(M, directed=True, indices=B + have).T
        self.D = D
        D.flags.writeable = False  # handed out as is where no distance changed
        fin = np.isfinite(D[self.head])
        self.tight = fin & (D[self.tail] + self.w[:, None] == D[self.head])  # (arcs, K)
        self.n_tight = np.zeros((V, K), np.int64)
        np.add.at(self.n_tight, self.head, self.tight.astype(np.int64))
        # (vertex, column) -> the entries its tight arcs lead to: CSR over flat keys v * K + T
        ta, tT = np.nonzero(self.tight)
        frm = self.tail[ta] * K + tT
        o = np.argsort(frm, kind="stable")
        self.t_indptr = np.searchsorted(frm[o], np.arange(V * K + 1))
        self.t_arc, self.t_to = ta[o], (self.head[ta] * K + tT)[o]
        # scratch of the updates (flat over (vertex, column)), left as found after each one
        self._left = self.n_tight.ravel().copy()
        self._invalid = np.zeros(V * K, bool)
        self._slot = np.zeros(V * K, np.int64)
        #: beyond this many invalid entries, the columns hit are recomputed whole
        self.max_invalid = max_invalid
        #: every table rebuilt once more than 1 / dense_at of the distances changed
        self.dense_at = 8
        # every exit of every domain, concatenated: its link, owner and far end's vertex
        self.x_link = np.concatenate(self.exit_link + [np.zeros(0, np.int64)])
        self.x_owner = np.repeat(np.arange(K), [len(ex) for ex in self.exits])
        self.x_end = pos[np.concatenate([ex[:, 1] for ex in self.exits] +
                                        [np.zeros(0, np.int64)])]
        self.x_start = np.r_[0, np.cumsum([len(ex) for ex in self.exits])]
        # h_A(u, x) + 1 per robot u and exit (x, y) of its domain (exact: integers)
        self.hx1 = [wa.tables[a].hops[:, wa.local[ex[:, 0]]] + 1.0
                    for a, ex in enumerate(self.exits)]
        self.choice, self.cost = [], []
        for a, ex in enumerate(self.exits):
            ch, c = self._table(a, ex, D)
            for arr in (ch, c):
                arr.flags.writeable = False  # shared by every state that keeps them
            self.choice.append(ch)
            self.cost.append(c)
        # who chose what: CSR over the keys g * K + T (g: an exit of the concatenation) of
        # the entries (robot row r, in domain order, and T) that take exit g towards T
        self.r_start = np.r_[0, np.cumsum([c.shape[0] for c in self.choice])]
        self.r_owner = np.repeat(np.arange(K), np.diff(self.r_start))
        r, T = np.nonzero(np.vstack(self.choice) >= 0) if K else (np.zeros(0, int),) * 2
        g = np.vstack(self.choice)[r, T] + self.x_start[self.r_owner[r]] if r.size else r
        o = np.argsort(g * K + T, kind="stable")
        self.c_indptr = np.searchsorted((g * K + T)[o], np.arange(self.x_link.size * K + 1))
        self.c_row, self.c_T = r[o], T[o]
        # the exits whose far end is vertex v: CSR over the vertices
        o = np.argsort(self.x_end, kind="stable")
        self.e_indptr = np.searchsorted(self.x_end[o], np.arange(V + 1))
        self.e_exit = o
        self.build_seconds = time.perf_counter() - t0

    def _table(self, a, ex, D):
        """(choice, cost) of domain a over its exits ``ex`` from D (every column)."""
        size = self.wa.tables[a].ids.size
        if not len(ex):
            ch, c = np.full((size, self.K), -1, np.int64), np.full((size, self.K), np.inf)
        else:
            ch, c = exit_costs(self.wa.tables[a].hops, self.wa.local[ex[:, 0]],
                               D[self.pos[ex[:, 1]]] - 1.0)
        c[:, a], ch[:, a] = 0.0, -1
        return ch, c

    # ---- one failure set -----------------------------------------------------------------
    def distances(self, down: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """(D after the failures, the flat keys v * K + T of the entries that changed, or None
        where none did) for ``down`` (n_edges + 1,) the failed links (its last entry False:
        the link -1 of the intra-domain and virtual arcs)."""
        K, gone = self.K, down[self.link]
        rem = np.flatnonzero(gone)
        if not rem.size:
            return self.D, None
        v, cut = np.unique(self.tail[rem], return_counts=True)
        dead = v[cut == self.cross_deg[v]]  # lost every link between domains: leaves
        if dead.size:
            gone = gone.copy()
            gone[_ranges(self.indptr, dead)[0]] = True
            gone[self.in_order[_ranges(self.in_indptr, dead)[0]]] = True
            rem = np.flatnonzero(gone)
        r, T = np.nonzero(self.tight[rem])
        if not r.size:
            return self.D, None
        # tight in-arcs left per entry (flat key v * K + T); an entry left with none is invalid
        left, invalid, n_tight = self._left, self._invalid, self.n_tight.ravel()
        key = self.head[rem[r]] * K + T
        np.subtract.at(left, key, 1)
        front = self._new_invalid(key)
        hit, out = [key], [front]
        total = front.size
        while front.size and total <= self.max_invalid:
            # an invalid entry's tight out-arcs no longer carry its value
            at, _ = _ranges(self.t_indptr, front)
            key = self.t_to[at[~gone[self.t_arc[at]]]]
            np.subtract.at(left, key, 1)
            hit.append(key)
            front = self._new_invalid(key)
            out.append(front)
            total += front.size
        P = np.concatenate(out)
        left[np.concatenate(hit)] = n_tight[np.concatenate(hit)]  # scratch back to base
        if total > self.max_invalid:  # too many: Dijkstra again in every column hit
            invalid[P] = False
            return self._columns(gone, np.unique(P % K))
        try:
            new = self._invalid_values(P, gone)
        finally:
            invalid[P] = False
        D = self.D.copy()
        flat = D.ravel()
        changed = P[new != flat[P]]
        flat[P] = new
        return D, changed

    def _new_invalid(self, key: np.ndarray) -> np.ndarray:
        """The entries among ``key`` (with repeats) left without a tight in-arc and not yet
        invalid, each once; flagged invalid."""
        key = key[(self._left[key] == 0) & ~self._invalid[key]]
        self._slot[key] = np.arange(key.size)
        key = key[self._slot[key] == np.arange(key.size)]  # the last of each repeat
        self._invalid[key] = True
        return key

    def _invalid_values(self, P: np.ndarray, gone: np.ndarray) -> np.ndarray:
        """The new D of the invalid entries ``P`` (flat keys, flagged in ``_invalid``): from
        their best live in-arc from a valid entry, relaxed over the arcs among them until
        nothing changes (the fixed point Dijkstra computes: the same rounded sums)."""
        K = self.K
        at, own = _ranges(self.in_indptr, P // K)
        arc = self.in_order[at]
        ok = ~gone[arc]
        arc, own = arc[ok], own[ok]
        u = self.tail[arc] * K + (P % K)[own]
        inner = self._invalid[u]
        d = np.full(P.size, np.inf)
        np.minimum.at(d, own[~inner], self.D.ravel()[u[~inner]] + self.w[arc[~inner]])
        slot = self._slot
        slot[P] = np.arange(P.size)
        q, dst, w = slot[u[inner]], own[inner], self.w[arc[inner]]
        while q.size:
            nd = d.copy()
            np.minimum.at(nd, dst, d[q] + w)
            if np.array_equal(nd, d):
                break
            d = nd
        return d

    def _columns(self, gone: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """D with the columns ``cols`` recomputed by Dijkstra on the graph less the arcs
        ``gone`` (for failure sets that invalidate many entries)."""
        import scipy.sparse as sp
        from scipy.sparse.csgraph import dijkstra

        V = self.B + self.K
        live = ~gone
        indptr = np.r_[0, np.cumsum(np.bincount(self.tail[live], minlength=V))]
        M = sp.csr_matrix((self.w[live], self.head[live], indptr), shape=(V, V))
        D = self.D.copy()
        D[:, cols] = dijkstra(M, directed=True, indices=self.B + cols).T
        return D, np.flatnonzero(D != self.D)

    def tables(self, failed) -> BorderTables:
        """The exit tables after the links ``failed`` (indices into ``wa.graph.edges``; only
        inter-domain ones matter) went down: equal to ``border_tables`` from scratch. Each
        domain that had to update its table counts its time in ``local_seconds``; the border
        graph's update and the search for the entries whose chosen exit failed or got longer
        count in ``border_seconds``."""
        wa, K = self.wa, self.K
        t0 = time.perf_counter()
        down = np.zeros(wa.graph.n_edges + 1, bool)
        down[np.asarray(failed, np.int64)] = True
        D, changed = self.distances(down)
        lost_all = down[self.x_link]
        # Distances only grow, so an entry whose chosen exit is live and whose far end kept
        # D in that column keeps its cost and its exit (every other exit only got longer):
        # only the entries that chose a failed exit, or one whose far end's D changed, move.
        gl = np.flatnonzero(lost_all)
        if changed is not None and self.dense_at * changed.size > self.D.size:
            # most distances moved (many links down): every table over again, as from scratch
            border_seconds = time.perf_counter() - t0
            return self._dense(lost_all, D, border_seconds)
        keys = [(gl[:, None] * K + np.arange(K)).ravel()]
        if changed is not None:
            at, own = _ranges(self.e_indptr, changed // K)
            keys.append(self.e_exit[at] * K + (changed % K)[own])
        keys = _distinct(np.concatenate(keys), self.x_link.size * K)
        at, _ = _ranges(self.c_indptr, keys)
        if at.size < 4096:
            o = np.argsort(self.c_row[at], kind="stable")
            rows, cols = self.c_row[at][o], self.c_T[at][o]
        else:  # many: sorted through a mask over every (row, column)
            flat = _distinct(self.c_row[at] * K + self.c_T[at], self.r_start[-1] * K)
            rows, cols = flat // K, flat % K
        todo = np.zeros(K, bool)
        todo[self.x_owner[gl]] = True
        todo[self.r_owner[rows]] = True
        cut = np.searchsorted(rows, self.r_start)
        border_seconds = time.perf_counter() - t0
        local = np.zeros(K)
        exits, choice, cost = list(self.exits), list(self.choice), list(self.cost)
        for a in np.flatnonzero(todo).tolist():
            t0 = time.perf_counter()
            s, e = self.x_start[a], self.x_start[a + 1]
            lost = lost_all[s:e]
            ends, hx1, ch = self.x_end[s:e], self.hx1[a], self.choice[a]
            live = self.exits[a]
            if lost.any():
                keep = ~lost
                live, ends, hx1 = live[keep], ends[keep], hx1[:, keep]
                ch = np.where(ch >= 0, (np.cumsum(keep) - 1)[ch], -1)
            c = self.cost[a]
            if not len(live):
                ch, c = np.full(c.shape, -1, np.int64), np.full(c.shape, np.inf)
                c[:, a] = 0.0
            else:
                u = rows[cut[a]:cut[a + 1]] - self.r_start[a]
                T = cols[cut[a]:cut[a + 1]]
                if u.size:
                    ch, c = ch.copy() if ch is self.choice[a] else ch, c.copy()
                    # h_A(u, x) + 1 + Dist(y, T): the sum border_tables.exit_costs forms
                    if 4 * u.size < c.size:  # a few entries
                        total = hx1[u] + (D[ends[None, :], T[:, None]] - 1.0)
                        best = total.argmin(axis=1)
                        val = total[np.arange(u.size), best]
                        best[~np.isfinite(val)] = -1
                        ch[u, T], c[u, T] = best, val
                    else:  # whole columns (the entries left out come out as they were)
                        T = np.unique(T)
                        total = hx1[:, :, None] + (D[ends][:, T] - 1.0)[None, :, :]
                        best = total.argmin(axis=1)
                        val = total.min(axis=1)
                        best[~np.isfinite(val)] = -1
                        ch[:, T], c[:, T] = best, val
            exits[a], choice[a], cost[a] = live, ch, c
            local[a] = time.perf_counter() - t0
        return BorderTables(exits, choice, cost, border_seconds, local)


    def _dense(self, lost_all, D, border_seconds) -> BorderTables:
        """Every domain's tables from D over its live exits (each timed)."""
        local = np.zeros(self.K)
        exits, choice, cost = [], [], []
        for a in range(self.K):
            t0 = time.perf_counter()
            live = self.exits[a][~lost_all[self.x_start[a]:self.x_start[a + 1]]]
            ch, c = self._table(a, live, D)
            exits.append(live)
            choice.append(ch)
            cost.append(c)
            local[a] = time.perf_counter() - t0
        return BorderTables(exits, choice, cost, border_seconds, local)


def border_base(wa) -> BorderBase:
    """``wa``'s :class:`BorderBase`, built on first use and kept on ``wa``."""
    base = getattr(wa, "_border_base", None)
    if base is None:
        base = wa._border_base = BorderBase(wa)
    return base

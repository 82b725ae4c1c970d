"""Many packets forwarded at once through a :class:`~fmnbench.routing.hierarchical.WideAreaState`.

:meth:`WideAreaState.route` takes one packet one hop at a time in Python. Here every packet in
flight takes its next hop in one NumPy step: the intra-domain next hop of robot u towards a
robot z of its domain comes from a table built once per :class:`WideArea` (the first
neighbour, in ascending order, one hop closer to z: the rule ``route`` follows), the exits from
the border tables. Only a packet about to cross a failed intra-domain arc leaves the batch for
that hop: its R3 detour is expanded by ``route``'s own ``_segment``. The routes are those of
``route``, packet for packet (tested).
"""

from __future__ import annotations

import numpy as np

from .walks import cut_loops

__all__ = ["next_hop_table", "batch_routes"]


def next_hop_table(wa) -> np.ndarray:
    """(N, S) for a robot u and a local index z of u's domain (S: the largest domain): the
    global id of u's first neighbour one hop closer to z inside the domain (-1: none)."""
    N = wa.graph.n_nodes
    S = max(t.ids.size for t in wa.tables)
    out = np.full((N, S), -1, np.int64)
    for tab in wa.tables:
        h = tab.hops
        for lu, nb in enumerate(tab.nbrs):
            if not nb.size:
                continue
            closer = h[nb] == h[lu] - 1  # (deg, |A|)
            first = np.argmax(closer, axis=0)
            ok = closer[first, np.arange(h.shape[1])] & np.isfinite(h[lu])
            out[tab.ids[lu], :h.shape[1]] = np.where(ok, tab.ids[nb[first]], -1)
    return out


def _edge_keys(wa):
    e = wa.graph.edges
    return e[:, 0] * wa.graph.n_nodes + e[:, 1]


def batch_routes(state, pairs: np.ndarray) -> list:
    """``[state.route(s, t) for s, t in pairs]``, computed a hop for every packet at a time
    (border exits; other metrics go packet by packet)."""
    wa = state.wa
    if state.border is None:
        return [state.route(int(s), int(t)) for s, t in pairs]
    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    P, N = len(pairs), wa.graph.n_nodes
    nh = wa.next_hops()
    keys = _edge_keys(wa)
    dead = np.zeros(wa.graph.n_edges + 1, bool)  # every failed link, and the sentinel
    dead[list(state.failed) + [wa.graph.n_edges]] = True
    down = np.zeros(wa.graph.n_edges + 1, bool)
    for a, links in enumerate(state._failed_local):
        for k in links:
            i, j = wa.tables[a].ids[wa.tables[a].graph.edges[k]]
            down[wa.index[(int(min(i, j)), int(max(i, j)))]] = True
    # exits of every domain in one array; choice as an index into it (-1: none)
    offs = np.cumsum([0] + [len(x) for x in state.border.exits])
    ex = np.vstack([x.reshape(-1, 2) for x in state.border.exits]
                   + [np.zeros((1, 2), np.int64)])  # a dummy row: no domain may have exits
    choice = np.full((N, len(wa)), -1, np.int64)
    for a, ch in enumerate(state.border.choice):
        choice[wa.tables[a].ids] = np.where(ch >= 0, ch + offs[a], -1)
    walks = [[int(s)] for s in pairs[:, 0]]
    lost = np.zeros(P, bool)
    cur = pairs[:, 0].copy()
    tgt = pairs[:, 1]
    T = wa.label[tgt]
    limit = 4 * N + 16
    live = np.flatnonzero(cur != tgt)
    while live.size:
        u, t = cur[live], tgt[live]
        a = wa.label[u]
        home = a == T[live]
        c = choice[u, T[live]]
        cx = np.where(c >= 0, c, 0)
        x, y = ex[cx, 0], ex[cx, 1]
        gone = ~home & (c < 0)
        cross = ~home & ~gone & (u == x)
        z = np.where(home, wa.local[t], wa.local[x])
        w = nh[u, z]
        gone |= ~cross & (w < 0)
        nxt = np.where(cross, y, w)
        if wa.direct and len(keys):  # t a live neighbour: deliver
            lo, hi = np.minimum(u, t), np.maximum(u, t)
            k = np.minimum(np.searchsorted(keys, lo * N + hi), len(keys))
            near = (k < len(keys)) & (keys[np.minimum(k, len(keys) - 1)] == lo * N + hi)
            near &= ~dead[k]
            gone &= ~near
            cross |= near
            nxt = np.where(near, t, nxt)
        step = ~gone & ~cross
        lo, hi = np.minimum(u, nxt), np.maximum(u, nxt)
        k = np.searchsorted(keys, lo * N + hi)
        detour = step & down[np.minimum(k, len(keys))] & (k < len(keys))
        lost[live[gone]] = True
        for i in np.flatnonzero(~gone & ~detour):
            walks[live[i]].append(int(nxt[i]))
            cur[live[i]] = nxt[i]
        for i in np.flatnonzero(detour):
            p, ai = live[i], int(a[i])
            seg = state._segment(ai, int(wa.local[u[i]]), int(wa.local[nxt[i]]))
            if seg is None:
                lost[p] = True
                continue
            walks[p] += [int(wa.tables[ai].ids[v]) for v in seg]
            cur[p] = walks[p][-1]
        over = [int(p) for p in live if len(walks[p]) > limit and not lost[p]]
        if over:
            p = over[0]
            raise RuntimeError(f"route {pairs[p, 0]} -> {pairs[p, 1]} did not end in "
                               f"{limit} hops")
        live = live[~lost[live] & (cur[live] != tgt[live])]
    return [(None, len(w) - 1) if lost[i] else (cut_loops(w), len(w) - 1)
            for i, w in enumerate(walks)]

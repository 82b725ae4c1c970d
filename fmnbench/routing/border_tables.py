"""Exit tables of the hierarchical routing weighed by robot hops (``domain_metric="border"``).

The *border graph* has a node per border robot (a robot with a live link into another domain)
and two kinds of edges: every live inter-domain link (weight 1) and, inside each domain, every
pair of its border robots, weighted by their hop distance in the domain's routed subgraph (the
base tables R3 keeps). Its shortest paths are the swarm's fewest-hop paths between border
robots (a path splits into segments inside one domain and links between domains). For a
domain T, ``Dist(y, T)`` is the least ``D(y, y') + m_T(y')`` over T's border robots y', with D
the border graph's distance and m_T(y') the mean hop distance from y' to T's robots inside T:
the expected hops to a robot of T drawn uniformly when the packet enters T at y'. (Entering at
the nearest y', m_T = 0, gave a mean hop stretch 0.005-0.03 higher on 1000 scenario robots.)

A robot u of domain A ≠ T holds, per other domain T, one exit: the live link (x, y) out of A
minimising ``h_A(u, x) + 1 + Dist(y, T)`` (first in sorted link order on ties): one entry per
domain, as with the domain-hop tables. A packet walks inside A towards x, crosses to y and
looks up y's exit there; until it enters T its cost (that sum) drops by at least one per hop,
so the route has no loop (inside T it follows T's tables to t). :func:`border_tables` builds
all of this from scratch over the live links (the border graph over all N + K nodes, K
Dijkstras, every domain's exits): the oracle of :mod:`fmnbench.routing.border_update`, which
updates the no-failure tables after inter-domain failures to the same arrays, bit for bit,
and is what :meth:`WideArea.state` uses by default.
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["BorderTables", "border_tables", "exit_costs", "live_exits"]


class BorderTables:
    """``exits[a]`` (X, 2): the live links out of domain a (its robot, the other end; global
    ids, sorted); ``choice[a]`` (|a|, K): the exit each robot of a takes towards each domain
    (-1: none, or a itself); ``cost[a]`` (|a|, K) its hops to that domain; ``border_seconds``
    the border graph's recompute, ``local_seconds`` (K,) each domain's exit-table update."""

    def __init__(self, exits, choice, cost, border_seconds, local_seconds):
        self.exits, self.choice, self.cost = exits, choice, cost
        self.border_seconds, self.local_seconds = border_seconds, local_seconds


def _border_distances(wa, exits) -> np.ndarray:
    """(N, K): for each border robot (rows of other robots are inf) and domain T, the least
    ``D(y, y') + m_T(y')`` over T's border robots y' (module docstring)."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import dijkstra

    N, K = wa.graph.n_nodes, len(wa)
    rows, cols, w = [], [], []
    border = []
    for a, ex in enumerate(exits):
        if not len(ex):
            border.append(np.zeros(0, np.int64))
            continue
        rows.append(ex[:, 0])
        cols.append(ex[:, 1])
        w.append(np.ones(len(ex)))
        b = np.unique(ex[:, 0])
        border.append(b)
        lb = wa.local[b]
        h = wa.tables[a].hops[np.ix_(lb, lb)]
        i, j = np.nonzero(np.isfinite(h) & (h > 0))
        rows.append(b[i])
        cols.append(b[j])
        w.append(h[i, j])
    dist = np.full((N, K), np.inf)
    if not rows:
        return dist
    # One Dijkstra per domain T from a virtual node v_T (index N + T) with a link v_T -> y' of
    # weight 1 + m_T(y') to each border robot y' of T (1 + : a zero weight would be no link);
    # the border graph is symmetric, so v_T's distance to y, less 1, is Dist(y, T).
    for T, b in enumerate(border):
        if b.size:
            h = wa.tables[T].hops[wa.local[b]]
            m = np.nanmean(np.where(np.isfinite(h), h, np.nan), axis=1)  # own 0: never empty
            rows.append(np.full(b.size, N + T))
            cols.append(b)
            w.append(1.0 + m)
    M = sp.coo_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(N + K, N + K)).tocsr()
    have = np.flatnonzero([b.size > 0 for b in border])
    D = dijkstra(M, directed=True, indices=N + have)  # (K', N + K)
    src = np.unique(np.concatenate(border))
    dist[np.ix_(src, have)] = D[:, src].T - 1.0
    return dist


def exit_costs(hops, lx, dist_y):
    """(choice, cost) over the exits (x, y) of one domain: ``hops`` its (|A|, |A|) hop table,
    ``lx`` the exits' local x, ``dist_y`` (X, C) Dist(y, T) for C target columns; the least
    h_A(u, x) + 1 + Dist(y, T) per robot and column (first exit on ties; -1 where infinite)."""
    total = hops[:, lx][:, :, None] + 1.0 + dist_y[None, :, :]  # (|A|, X, C)
    ch = np.argmin(total, axis=1)
    c = np.take_along_axis(total, ch[:, None, :], axis=1)[:, 0, :]
    return np.where(np.isfinite(c), ch, -1), c


def live_exits(wa, live_cross: np.ndarray) -> list:
    """Per domain, its live links out (its robot, the other end), sorted."""
    e = wa.graph.edges[live_cross]
    both = np.vstack([e, e[:, ::-1]])
    both = both[np.lexsort((both[:, 1], both[:, 0]))]
    owner = wa.label[both[:, 0]]
    return [both[owner == a] for a in range(len(wa))]


def border_tables(wa, live_cross: np.ndarray, timed: np.ndarray) -> BorderTables:
    """The exit tables of ``wa`` (a :class:`~fmnbench.routing.hierarchical.WideArea`) over the
    live inter-domain links ``live_cross`` (indices into ``wa.graph.edges``), from scratch
    (the oracle of :mod:`fmnbench.routing.border_update`); the domains flagged in ``timed``
    (K,) count their update in ``local_seconds``."""
    K = len(wa)
    exits = live_exits(wa, live_cross)
    t0 = time.perf_counter()
    dist = _border_distances(wa, exits)
    border_seconds = time.perf_counter() - t0
    local = np.zeros(K)
    choice, cost = [], []
    for a, ex in enumerate(exits):
        t0 = time.perf_counter()
        size = wa.tables[a].ids.size
        if not len(ex):
            c = np.full((size, K), np.inf)
            ch = np.full((size, K), -1, np.int64)
        else:
            ch, c = exit_costs(wa.tables[a].hops, wa.local[ex[:, 0]], dist[ex[:, 1]])
        c[:, a], ch[:, a] = 0.0, -1
        choice.append(ch)
        cost.append(c)
        if timed[a]:
            local[a] = time.perf_counter() - t0
    return BorderTables(exits, choice, cost, border_seconds, local)

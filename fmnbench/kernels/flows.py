"""Taichi kernel for R3's detour flows: per link, a maximum flow around it.

For every link ``l = (i, j)`` of an undirected graph, :func:`detour_max_flows` pushes flow from
``i`` to ``j`` in the graph without ``l``, each other link ``k`` carrying at most
``capacity[k]`` in either direction, until ``target[l]`` is reached or no augmenting path is
left (Edmonds–Karp: breadth-first shortest augmenting paths, so it ends for real-valued
capacities too). It writes the signed flow per link (positive from ``ends[k, 0]`` to
``ends[k, 1]``), the value reached, and the vertices still reachable from ``i`` in the residual
graph: when the value falls short of the target they are the source side of a minimum cut.

The graph comes as a vertex CSR of (neighbour, link) pairs. Each link's search is one iteration
of the outer (parallel) loop and owns its rows of the scratch arrays, so nothing races whatever
the chunking. Nothing here calls ``ti.init``: callers run :func:`fmnbench.core.runtime.ensure_init`.
"""

import taichi as ti

from .types import f64_1d, f64_2d, i32_1d, i32_2d


@ti.kernel
def detour_max_flows(
    indptr: i32_1d,
    neighbour: i32_1d,
    via: i32_1d,
    ends: i32_2d,
    capacity: f64_1d,
    target: f64_1d,
    flow: f64_2d,
    value: f64_1d,
    side: i32_2d,
    parent_v: i32_2d,
    parent_k: i32_2d,
    queue: i32_2d,
    residual_floor: ti.f64,
    rel_tol: ti.f64,
):
    """``flow`` (L × L), ``value`` (L,), ``side`` (L × n) are overwritten; ``parent_v``,
    ``parent_k``, ``queue`` (L × n) are scratch. A residual capacity at or below
    ``residual_floor`` counts as none; a flow within ``rel_tol`` of its target is complete."""
    n = indptr.shape[0] - 1
    n_links = ends.shape[0]
    for l in range(n_links):
        s = ends[l, 0]
        t = ends[l, 1]
        for k in range(n_links):
            flow[l, k] = 0.0
        got = 0.0
        searching = True
        while searching:
            for v in range(n):
                side[l, v] = 0
            side[l, s] = 1
            head = 0
            tail = 1
            queue[l, 0] = s
            found = False
            while head < tail and not found:
                v = queue[l, head]
                head += 1
                for e in range(indptr[v], indptr[v + 1]):
                    k = via[e]
                    u = neighbour[e]
                    if k != l and side[l, u] == 0:
                        r = capacity[k] + flow[l, k]
                        if ends[k, 0] == v:
                            r = capacity[k] - flow[l, k]
                        if r > residual_floor:
                            side[l, u] = 1
                            parent_v[l, u] = v
                            parent_k[l, u] = k
                            queue[l, tail] = u
                            tail += 1
                            if u == t:
                                found = True
                                break
            if not found:
                searching = False
            else:
                push = target[l] - got
                u = t
                while u != s:
                    v = parent_v[l, u]
                    k = parent_k[l, u]
                    r = capacity[k] + flow[l, k]
                    if ends[k, 0] == v:
                        r = capacity[k] - flow[l, k]
                    push = ti.min(push, r)
                    u = v
                u = t
                while u != s:
                    v = parent_v[l, u]
                    k = parent_k[l, u]
                    if ends[k, 0] == v:
                        flow[l, k] += push
                    else:
                        flow[l, k] -= push
                    u = v
                got += push
                if got >= target[l] * (1.0 - rel_tol):
                    searching = False
        value[l] = got

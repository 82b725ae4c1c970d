"""A slow, plain-Python FMMLIB2D quad-tree and FMN: the oracle for the Taichi versions.

Written from the rules, not from the kernels: recursive splitting with geometric comparisons,
a floating-point touching test with a 1e-4 tolerance, brute-force nearest pairs and a
brute-force Kruskal for the bridge rule.
"""

from __future__ import annotations

import math


def oracle_tree(vertices, extra, leaf_size, max_level=30):
    """Leaves as dicts: level, cx, cy, side, vertex ids, extra ids."""
    allpts = list(vertices) + list(extra)
    if allpts:
        xs = [p[0] for p in allpts]
        ys = [p[1] for p in allpts]
        cx, cy = (min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2
        side = max(max(xs) - min(xs), max(ys) - min(ys))
    else:
        cx = cy = 0.0
        side = 1.0
    if side <= 0:
        side = 1.0
    x0, y0 = cx - side / 2, cy - side / 2
    leaves = []

    def split(level, ix, iy, vids, eids):
        if (len(vids) > leaf_size or len(eids) > leaf_size) and level < max_level:
            s = side / 2 ** (level + 1)
            # Split lines of this box; a point on a line goes to the lower/left child.
            mx = x0 + (2 * ix + 1) * s
            my = y0 + (2 * iy + 1) * s
            for q in range(4):
                qx, qy = q & 1, q >> 1

                def inside(p, qx=qx, qy=qy):
                    return ((p[0] > mx) == bool(qx)) and ((p[1] > my) == bool(qy))

                cv = [i for i in vids if inside(vertices[i])]
                ce = [i for i in eids if inside(extra[i])]
                if cv or ce:
                    split(level + 1, 2 * ix + qx, 2 * iy + qy, cv, ce)
        else:
            s = side / 2**level
            leaves.append(dict(level=level, side=s, cx=x0 + (ix + 0.5) * s,
                               cy=y0 + (iy + 0.5) * s, vertices=sorted(vids),
                               extra=sorted(eids)))

    split(0, 0, 0, list(range(len(vertices))), list(range(len(extra))))
    return leaves


def touching(a, b, rel_tol=1e-4):
    tol = rel_tol * min(a["side"], b["side"])
    return (abs(a["cx"] - b["cx"]) <= (a["side"] + b["side"]) / 2 + tol
            and abs(a["cy"] - b["cy"]) <= (a["side"] + b["side"]) / 2 + tol)


def shares_side(a, b, rel_tol=1e-4):
    """The closed squares touch and their x or y extents overlap by a positive length."""
    tol = rel_tol * min(a["side"], b["side"])

    def overlap(c):
        lo = max(a[c] - a["side"] / 2, b[c] - b["side"] / 2)
        hi = min(a[c] + a["side"] / 2, b[c] + b["side"] / 2)
        return hi - lo

    return touching(a, b, rel_tol) and (overlap("cx") > tol or overlap("cy") > tol)


def adjacent(a, b, reading="touching"):
    """Leaves a and b are adjacent under ``reading`` (touching / edge / colleague)."""
    if reading == "edge":
        return shares_side(a, b)
    if reading == "colleague":
        return a["level"] == b["level"] and touching(a, b)
    return touching(a, b)


def _d2(p, q):
    dx, dy = p[0] - q[0], p[1] - q[1]
    return dx * dx + dy * dy


def leaf_clique(vertices, leaf, clique="full"):
    """The pairs rule 1 links inside ``leaf`` under the variant ``clique``."""
    vs = sorted(leaf["vertices"])
    pairs = [(a, b) for i, a in enumerate(vs) for b in vs[i + 1:]]
    if clique == "full" or len(vs) < 2:
        return pairs
    if clique == "star":
        hub = min(vs, key=lambda v: (_d2(vertices[v], (leaf["cx"], leaf["cy"])), v))
        return [(hub, v) for v in vs if v != hub]
    if clique == "mst":
        parent = {v: v for v in vs}

        def find(a):
            while parent[a] != a:
                a = parent[a]
            return a

        out = []
        for _, a, b in sorted((_d2(vertices[a], vertices[b]), a, b) for a, b in pairs):
            if find(a) != find(b):
                parent[find(a)] = find(b)
                out.append((a, b))
        return out
    # gabriel: distinct locations by their lowest id, copies hang off it
    rep = {}
    for v in vs:
        rep.setdefault(tuple(vertices[v]), v)
    reps = sorted(rep.values())
    out = [(rep[tuple(vertices[v])], v) for v in vs if rep[tuple(vertices[v])] != v]
    for i, a in enumerate(reps):
        for b in reps[i + 1:]:
            pa, pb = vertices[a], vertices[b]
            if all((pa[0] - vertices[w][0]) * (pb[0] - vertices[w][0])
                   + (pa[1] - vertices[w][1]) * (pb[1] - vertices[w][1]) > 0
                   for w in reps if w not in (a, b)):
                out.append((a, b))
    return out


def oracle_fmn(vertices, extra, leaf_size, connect="bridge", adjacency="touching",
               clique="full"):
    """Dict (i, j) -> kind name for the FMN rules; plus the component count before bridging."""
    leaves = oracle_tree(vertices, extra, leaf_size)
    edges = {}

    def add(i, j, kind):
        key = (min(i, j), max(i, j))
        if key not in edges and i != j:
            edges[key] = kind

    for leaf in leaves:
        for a, b in leaf_clique(vertices, leaf, clique):
            add(a, b, "clique")
    for ia, a in enumerate(leaves):
        for b in leaves[ia + 1:]:
            if a["vertices"] and b["vertices"] and adjacent(a, b, adjacency):
                best = min((_d2(vertices[u], vertices[v]), min(u, v), max(u, v))
                            for u in a["vertices"] for v in b["vertices"])
                add(best[1], best[2], "adjacent")
    n = len(vertices)
    has_edge = set()
    for i, j in edges:
        has_edge.update((i, j))
    if n > 1:
        for u in range(n):
            if u not in has_edge:
                best = min((_d2(vertices[u], vertices[v]), min(u, v), max(u, v))
                           for v in range(n) if v != u)
                add(best[1], best[2], "isolated")
    parent, find = _union_find(n, edges)
    comps = len({find(i) for i in range(n)})
    if connect == "bridge" and comps > 1:
        cand = sorted((math.dist(vertices[i], vertices[j]), i, j)
                      for i in range(n) for j in range(i + 1, n))
        for _, i, j in cand:
            ri, rj = find(i), find(j)
            if ri != rj:
                parent[ri] = rj
                add(i, j, "bridge")
    return edges, comps, leaves


def _union_find(n, edges):
    """Plain union-find over ``edges``: the parent list and its find function."""
    parent = list(range(n))

    def find(a):
        while parent[a] != a:
            a = parent[a]
        return a

    for i, j in edges:
        parent[find(i)] = find(j)
    return parent, find

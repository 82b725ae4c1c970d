"""Brute-force definitions of the topology-control families (tests only): plain Python loops
over all pairs and triples, written from the issue's definitions, not from the library code.

Keys are ``(|uv|², max id, min id)``; ``|uv|²`` is computed as ``dx*dx + dy*dy`` and the radio
range test as ``hypot <= r``. Lattice inputs use small integers, where all of this is exact.
"""

from __future__ import annotations

import math
from fractions import Fraction


def d2(p, a, b):
    dx, dy = p[a][0] - p[b][0], p[a][1] - p[b][1]
    return dx * dx + dy * dy


def key(p, a, b):
    return (d2(p, a, b), max(a, b), min(a, b))


def near(p, a, b, r):
    return r is None or math.hypot(p[a][0] - p[b][0], p[a][1] - p[b][1]) <= r


def pairs_in_range(p, r):
    n = len(p)
    return [(a, b) for a in range(n) for b in range(a + 1, n) if near(p, a, b, r)]


def _kruskal(p, nodes, links):
    parent = {x: x for x in nodes}

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    out = set()
    for a, b in sorted(links, key=lambda e: key(p, *e)):
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[ra] = rb
            out.add((min(a, b), max(a, b)))
    return out


def emst(p, r=None):
    return _kruskal(p, range(len(p)), pairs_in_range(p, r))


def rng(p, r=None):
    n = len(p)
    return {(a, b) for a, b in pairs_in_range(p, r)
            if not any(max(d2(p, a, w), d2(p, b, w)) < d2(p, a, b)
                       for w in range(n) if w not in (a, b))}


def beta_skeleton(p, beta, r=None):
    """Exact rational arithmetic on the lune's two open discs (closed at beta = 1)."""
    n = len(p)
    q = [(Fraction(x), Fraction(y)) for x, y in p]
    b = Fraction(beta)
    out = set()
    for u, v in pairs_in_range(p, r):
        (ux, uy), (vx, vy) = q[u], q[v]
        rad2 = (b / 2) ** 2 * ((ux - vx) ** 2 + (uy - vy) ** 2)
        c1 = ((1 - b / 2) * ux + b / 2 * vx, (1 - b / 2) * uy + b / 2 * vy)
        c2 = (b / 2 * ux + (1 - b / 2) * vx, b / 2 * uy + (1 - b / 2) * vy)

        def inside(w, c, rad2=rad2):  # open discs; at beta = 1 the closed disc (the Gabriel graph)
            e = (q[w][0] - c[0]) ** 2 + (q[w][1] - c[1]) ** 2
            return e <= rad2 if b == 1 else e < rad2

        if not any(inside(w, c1) and inside(w, c2) for w in range(n) if w not in (u, v)):
            out.add((u, v))
    return out


def xtc(p, r=None):
    n = len(p)
    return {(a, b) for a, b in pairs_in_range(p, r)
            if not any(key(p, a, w) < key(p, a, b) and key(p, b, w) < key(p, a, b)
                       for w in range(n) if w not in (a, b))}


def lmst(p, r, variant="union"):
    n = len(p)
    chose = {}
    for u in range(n):
        nodes = [u] + [w for w in range(n) if w != u and near(p, u, w, r)]
        links = [(a, b) for i, a in enumerate(nodes) for b in nodes[i + 1:] if near(p, a, b, r)]
        chose[u] = {e for e in _kruskal(p, nodes, links) if u in e}
    arcs = [e for u in range(n) for e in chose[u]]
    if variant == "union":
        return set(arcs)
    return {e for e in set(arcs) if e in chose[e[0]] and e in chose[e[1]]}


def cone(p, u, w, k):
    """Cone index of direction u->w; exact sign tests when k is 4 or 8 (lattice boundaries)."""
    dx, dy = p[w][0] - p[u][0], p[w][1] - p[u][1]
    if k in (4, 8):
        octant = [dx > 0 and dy >= 0 and dy < dx, dx > 0 and dy >= dx,
                  dx <= 0 and dy > 0 and dy > -dx, dy > 0 and dy <= -dx,
                  dx < 0 and dy <= 0 and -dy < -dx, dx < 0 and -dy >= -dx,
                  dx >= 0 and dy < 0 and -dy > dx, dy < 0 and -dy <= dx]
        o = octant.index(True) if any(octant) else 0
        return o * k // 8
    t = math.atan2(dy, dx) % (2 * math.pi)
    return min(int(t * k / (2 * math.pi)), k - 1)


def _best_per_cone(p, k, r, score):
    """Undirected links from each u to the in-range w of smallest score(u, w, cone) per cone."""
    n = len(p)
    out = set()
    for u in range(n):
        best = {}
        for w in range(n):
            if w != u and near(p, u, w, r):
                c = cone(p, u, w, k)
                s = score(u, w, c)
                if c not in best or s < best[c][0]:
                    best[c] = (s, w)
        out |= {(min(u, w), max(u, w)) for _, w in best.values()}
    return out


def yao(p, k, r=None):
    return _best_per_cone(p, k, r, lambda u, w, c: key(p, u, w))


def theta(p, k, r=None):
    def score(u, w, c):
        phi = (c + 0.5) * 2 * math.pi / k
        dx, dy = p[w][0] - p[u][0], p[w][1] - p[u][1]
        return (dx * math.cos(phi) + dy * math.sin(phi), key(p, u, w))

    return _best_per_cone(p, k, r, score)


def knn(p, k, r=None, mutual=False):
    n = len(p)
    arcs = set()
    for u in range(n):
        cand = sorted((w for w in range(n) if w != u and near(p, u, w, r)),
                      key=lambda w, u=u: key(p, u, w))
        arcs |= {(u, w) for w in cand[:k]}
    if mutual:
        return {(min(a, b), max(a, b)) for a, b in arcs if (b, a) in arcs}
    return {(min(a, b), max(a, b)) for a, b in arcs}


def _max_gap(angles):
    s = sorted(angles)
    gaps = [s[0] + 2 * math.pi - s[-1]] + [b - a for a, b in zip(s, s[1:])]
    return max(gaps)


def _coverage(angles, alpha):
    """The union of the arcs [θ - α/2, θ + α/2] as a sorted list of intervals of [0, 2π)."""
    tau = 2 * math.pi
    pieces = []
    for t in angles:
        a, b = t - alpha / 2, t + alpha / 2
        if b - a >= tau:
            return [(0.0, tau)]
        a %= tau
        b = a + alpha
        pieces += [(a, min(b, tau))] + ([(0.0, b - tau)] if b > tau else [])
    pieces.sort()
    merged = []
    for a, b in pieces:
        if merged and a <= merged[-1][1] + 1e-12:
            merged[-1] = (merged[-1][0], max(merged[-1][1], b))
        else:
            merged.append((a, b))
    return merged


def _same_cover(c1, c2):
    return len(c1) == len(c2) and all(abs(a1 - a2) < 1e-9 and abs(b1 - b2) < 1e-9
                                      for (a1, b1), (a2, b2) in zip(c1, c2))


def cbtc(p, r, alpha=2 * math.pi / 3, shrink_back=False):
    n = len(p)
    arcs = set()
    for u in range(n):
        cand = sorted((w for w in range(n) if w != u and near(p, u, w, r)),
                      key=lambda w, u=u: key(p, u, w))

        def ang(w, u=u):
            return math.atan2(p[w][1] - p[u][1], p[w][0] - p[u][0]) % (2 * math.pi)

        chosen, covered = list(cand), False
        for radius2 in sorted({d2(p, u, w) for w in cand}):
            inner = [w for w in cand if d2(p, u, w) <= radius2]
            if _max_gap([ang(w) for w in inner]) <= alpha:
                chosen, covered = inner, True
                break
        if shrink_back and not covered:
            full = _coverage([ang(w) for w in chosen], alpha)
            while chosen:
                far = max(d2(p, u, w) for w in chosen)
                rest = [w for w in chosen if d2(p, u, w) < far]
                if rest and _same_cover(_coverage([ang(w) for w in rest], alpha), full):
                    chosen = rest
                else:
                    break
        arcs |= {(min(u, w), max(u, w)) for w in chosen}
    return arcs

"""GPSR (Karp & Kung, MobiCom 2000): stateless geographic routing, the MANET standard.

*Greedy mode*: a robot forwards to its neighbour (any live link) closest to the target, when
that neighbour is strictly closer than itself. Where none is (a local maximum), the packet
enters *perimeter mode* on a planar subgraph P: it records L_p (where greedy failed) and L_f
(where it entered the current face, first L_p), leaves on the first P-link counterclockwise
from the line to the target, and then follows the *right-hand rule*: arriving at x from y,
the next link is the next one counterclockwise about x from (x, y). When a link would cross
the segment L_f → target at a point closer to the target than L_f, the packet changes face
(L_f becomes that point, the next link is the one after it counterclockwise). It returns to
greedy at the first robot closer to the target than L_p, and is dropped when it is about to
cross its current face's first link a second time in the same direction (the target is
unreachable).

P is the graph's links that are also Gabriel edges of all the robots (the closed diametral disk
holds no other robot): a subgraph of the Gabriel graph, so planar; on a range-limited graph
(RGG within R) it is the Gabriel planarisation GPSR uses, connected whenever the graph is.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.graph import Graph

__all__ = ["GPSR", "gpsr", "planar_subgraph", "face_walk"]


def planar_subgraph(graph: Graph) -> Graph:
    """The links of ``graph`` that are Gabriel edges of its points (planar)."""
    from ..graphs.proximity import gabriel

    keep = gabriel(graph.points).edge_set()
    mask = np.array([(int(i), int(j)) in keep for i, j in graph.edges.tolist()], bool)
    return Graph.from_edges(graph.points, graph.edges[mask].reshape(-1, 2),
                            name=f"P({graph.name})")


def _ccw_order(graph: Graph, points: np.ndarray) -> list:
    """Per vertex, its neighbours in counterclockwise order of angle (from -π)."""
    indptr, idx, _ = graph.csr()
    out = []
    for v in range(graph.n_nodes):
        nb = idx[indptr[v]:indptr[v + 1]]
        d = points[nb] - points[v]
        ang = np.arctan2(d[:, 1], d[:, 0])
        out.append([int(w) for w in nb[np.lexsort((nb, ang))]])
    return out


def _next_ccw(order: list, points, x: int, y: int) -> int:
    """The neighbour of ``x`` next counterclockwise about x after its neighbour ``y``."""
    nb = order[x]
    return nb[(nb.index(y) + 1) % len(nb)]


def _first_ccw(order: list, points, x: int, target) -> int | None:
    """The neighbour of ``x`` first counterclockwise from the ray x → ``target``."""
    nb = order[x]
    if not nb:
        return None
    base = math.atan2(target[1] - points[x][1], target[0] - points[x][0])
    two_pi = 2 * math.pi

    def turn(w):
        a = math.atan2(points[w][1] - points[x][1], points[w][0] - points[x][0]) - base
        a %= two_pi
        return (a if a > 0 else two_pi, w)

    return min(nb, key=turn)


def face_walk(graph: Graph, v: int, w: int) -> list:
    """The darts of the face to the right-hand side of dart v → w (right-hand rule) of the
    straight-line drawing of the planar ``graph``, from (v, w) until it comes back."""
    order = _ccw_order(graph, graph.points)
    darts = [(int(v), int(w))]
    while True:
        a, b = darts[-1]
        nxt = (b, _next_ccw(order, graph.points, b, a))
        if nxt == darts[0]:
            return darts
        darts.append(nxt)


def _crossing(p, q, a, b):
    """The point where segments p-q and a-b cross (not at p or q's ends only), or None."""
    r = (q[0] - p[0], q[1] - p[1])
    s = (b[0] - a[0], b[1] - a[1])
    den = r[0] * s[1] - r[1] * s[0]
    if den == 0:
        return None
    ap = (a[0] - p[0], a[1] - p[1])
    t = (ap[0] * s[1] - ap[1] * s[0]) / den
    u = (ap[0] * r[1] - ap[1] * r[0]) / den
    if 0 < t < 1 and 0 <= u <= 1:
        return (p[0] + t * r[0], p[1] + t * r[1])
    return None


class GPSR:
    """GPSR over ``graph`` (greedy on every live link) and ``planar`` (default
    :func:`planar_subgraph`) without the links ``failed``."""

    def __init__(self, graph: Graph, planar: Graph | None = None, failed=()):
        from .flat import surviving

        self.graph = surviving(graph, failed)
        if planar is None:
            planar = planar_subgraph(self.graph)
        else:
            alive = self.graph.edge_set()
            keep = [e for e in planar.edges.tolist() if tuple(e) in alive]
            planar = Graph.from_edges(graph.points, np.array(keep, np.int64).reshape(-1, 2))
        self.planar = planar
        self.points = [tuple(map(float, p)) for p in graph.points]
        indptr, idx, _ = self.graph.csr()
        self._nbrs = [idx[indptr[v]:indptr[v + 1]].tolist() for v in range(graph.n_nodes)]
        self._order = _ccw_order(planar, graph.points)

    def entries(self) -> np.ndarray:
        """(N,) state per robot: one position per neighbour."""
        return self.graph.degrees().astype(np.int64)

    def route(self, s: int, t: int) -> list | None:
        """Robots visited from ``s`` to ``t`` (every hop), or None when the packet is dropped."""
        P, order = self.points, self._order
        tp = P[t]

        def dist(v):
            return math.hypot(P[v][0] - tp[0], P[v][1] - tp[1])

        walk, u = [int(s)], int(s)
        greedy, prev = True, None
        limit = 8 * (self.graph.n_nodes + self.planar.n_edges) + 16
        while u != t:
            if len(walk) > limit:
                return None
            if greedy:
                best = min(self._nbrs[u], key=lambda w: (dist(w), w), default=None)
                if best is not None and dist(best) < dist(u):
                    walk.append(best)
                    u = best
                    continue
                greedy = False
                lf = P[u]  # L_p = L_f at the start; only |L_p - t| is kept
                d_lp = dist(u)
                w = _first_ccw(order, P, u, tp)
                if w is None:
                    return None
                lf, w = self._face_change(u, w, lf, tp)
                e0 = (u, w)
            else:
                if dist(u) < d_lp:
                    greedy = True
                    continue
                w = _next_ccw(order, P, u, prev)
                lf_new, w = self._face_change(u, w, lf, tp)
                if lf_new != lf:
                    lf, e0 = lf_new, (u, w)
                elif (u, w) == e0:
                    return None
            prev, u = u, w
            walk.append(u)
        return walk

    def _face_change(self, u, w, lf, tp):
        """Rotate past links (u, w) that cross L_f → target closer to it than L_f: (the new
        L_f, the link to take)."""
        P, order = self.points, self._order
        d_lf = math.hypot(lf[0] - tp[0], lf[1] - tp[1])
        for _ in range(len(order[u]) + 1):
            x = _crossing(P[u], P[w], lf, tp)
            if x is None or math.hypot(x[0] - tp[0], x[1] - tp[1]) >= d_lf:
                return lf, w
            lf = x
            d_lf = math.hypot(lf[0] - tp[0], lf[1] - tp[1])
            w = _next_ccw(order, P, u, w)
        return lf, w


def gpsr(graph: Graph, failed=(), planar: Graph | None = None) -> GPSR:
    """GPSR over ``graph`` without the links ``failed`` (module docstring)."""
    if not isinstance(graph, Graph):
        raise ValueError(f"graph must be a fmnbench Graph; got {type(graph).__name__}")
    return GPSR(graph, planar, failed)

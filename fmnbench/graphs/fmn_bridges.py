"""Rule 4 of the FMN: the bridges, shortest edges joining the components that rules 1-3 leave
(Kruskal over components, by three routes: Delaunay edges, a lazy Kruskal over component pairs,
Borůvka rounds on the quad-tree), and a stable FMN's edges with them
(:func:`bridged_edges`, shared by :mod:`fmnbench.graphs.fmn_rules` and
:mod:`fmnbench.graphs.fmn_follow`)."""

from __future__ import annotations

import time

import numpy as np

from ..core import csr
from ..core.graph import Kind
from ..core.validate import check_choice
from ..tree.build import QuadTree
from .fmn_parts import _assemble, _lengths, _take_rows, sorted_work

#: The component-pair route of :func:`bridge_edges` runs for at most this many components
#: (its lazy heap holds a bound for every pair) and at least this many points.
PAIRS_MAX_COMPONENTS = 256
PAIRS_MIN_POINTS = 20_000


def bridge_edges(points: np.ndarray, label: np.ndarray, method: str = "auto",
                 tree: QuadTree | None = None) -> np.ndarray:
    """Shortest edges joining the components (``label`` per point) into one (Kruskal).

    ``points`` are best given in a working frame (lengths are compared as computed). Edges
    are ordered by (hypot length, lower id, higher id), a strict total order, so the result is
    the unique minimum spanning tree of the components under it. Two routes give it:

    * ``"delaunay"``: Kruskal over the Delaunay edges between different components (the
      shortest edge across any cut of the point set is a Gabriel, hence Delaunay, edge);
    * ``"pairs"``: a lazy Kruskal over pairs of components, needing no global triangulation:
      every pair enters a heap keyed by the distance of the components' bounding boxes (a
      lower bound); a popped bound whose components are still apart is replaced by the pair's
      exact shortest edge (k-d tree queries from the points of the smaller component that lie
      near the other's box), a popped exact edge joins its components if they are apart;
    * ``"tree"`` (needs ``tree``, a quad-tree whose ``work_vertices`` are ``points``): Borůvka
      rounds, each adding the shortest edge out of every component but the largest, found by
      walks of the tree (:mod:`fmnbench.kernels.bridges`), until one component remains.

    ``"auto"`` takes ``"tree"`` when ``tree`` is given, else ``"pairs"`` for few components
    on many points, else ``"delaunay"``.
    """
    check_choice(method, ("auto", "delaunay", "pairs", "tree"), "method")
    if method == "tree" and tree is None:
        raise ValueError("bridge_edges: method='tree' needs the tree")
    n = len(points)
    label = np.asarray(label, np.int64)
    if n:  # labels renumbered 0..n_comp-1 in their order (np.unique's inverse, without a sort)
        present = np.bincount(label - label.min()) > 0
        label = (np.cumsum(present) - 1)[label - label.min()]
    n_comp = int(label.max()) + 1 if n else 0
    if n_comp <= 1 or n < 2:
        return np.zeros((0, 2), np.int64)
    if method == "auto" and tree is not None:
        method = "tree"
    elif method == "auto":
        method = ("pairs" if n_comp <= PAIRS_MAX_COMPONENTS and n >= PAIRS_MIN_POINTS
                  else "delaunay")
    if method == "tree":
        if len(tree.vertices) != n:
            raise ValueError(f"bridge_edges: the tree has {len(tree.vertices)} vertices; "
                             f"points have {n}")
        return _bridge_tree(points, label, n_comp, tree)
    if method == "pairs":
        return _bridge_pairs(points, label, n_comp)
    from .proximity import delaunay

    cand = delaunay(points).edges
    cand = cand[label[cand[:, 0]] != label[cand[:, 1]]]
    length = _lengths(points, cand)
    cand = cand[np.lexsort((cand[:, 1], cand[:, 0], length))]
    find, union = _union_find(n_comp)
    chosen = []
    for u, v in cand.tolist():
        if union(label[u], label[v]):
            chosen.append((u, v))
            if len(chosen) == n_comp - 1:
                break
    return np.asarray(chosen, dtype=np.int64).reshape(-1, 2)


def _bridge_tree(points: np.ndarray, label: np.ndarray, n_comp: int, tree: QuadTree):
    """The ``"tree"`` route of :func:`bridge_edges` (Borůvka). Each round, every component
    but the largest gets its shortest outgoing edge under (hypot length, lower id, higher id):
    one walk of the tree gives the least squared distance and a pair at it, which is that edge
    when every other pair lies beyond a relative 1e-12 of it (squared distances and hypot
    lengths order pairs alike up to rounding); else a second walk lists the pairs within that
    margin and the exact order picks among them. Under a strict total order these edges are
    edges of the unique minimum spanning tree of the components, so the result is
    Kruskal's.

    The vertices stay grouped by their original component (``label``) through the rounds; a
    round's component is a list of original ones (``root``: the current component of each),
    so a round costs no pass over all vertices, and each vertex keeps a lower bound on its
    distance to the other components (``lb``), which lets the walks pass over the interior
    vertices of large components."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from ..core.runtime import ensure_init
    from ..kernels import bridges as KB
    from ..kernels import clique_pairs as KC

    ensure_init()
    order = np.asarray(tree.vertex_order, np.int64)
    sorted_pts = sorted_work(tree) if points is tree.work_vertices else _take_rows(points, order)
    is_leaf = tree.is_leaf
    args = (np.ascontiguousarray(tree.work_center, np.float64),
            np.ascontiguousarray(tree.work_side, np.float64), tree.vertex_start, tree.vertex_end,
            is_leaf.astype(np.int32), tree.skip)
    vs, ve = tree.vertex_start, tree.vertex_end
    children = np.ascontiguousarray(tree.children, np.int32)
    leaves = np.flatnonzero(is_leaf).astype(np.int32)  # pre-order: they cover the sorted ones
    leaf_at = np.repeat(leaves, ve[leaves] - vs[leaves])
    parent = np.ascontiguousarray(tree.parent, np.int32)
    lab0 = label[order].astype(np.int32)  # original component per sorted position
    size0 = np.bincount(lab0, minlength=n_comp)
    pstart = csr.offsets(size0)
    grouped = np.empty(len(lab0), np.int64)  # the positions by original component, in order
    KC.group_order(lab0.astype(np.int64), pstart[:-1].copy(), grouped)
    grouped = grouped.astype(np.int32)
    root = np.arange(n_comp, dtype=np.int32)  # current component of each original one
    base = np.full(len(vs), -1, np.int32)  # per box, all its vertices' one original label, or -1
    box_label = np.empty(len(vs), np.int32)
    KB.box_labels_mapped(lab0, root, base, args[2], args[3], children, args[4], box_label)
    base = box_label
    lb = np.zeros(len(lab0))
    n_cur = n_comp
    chosen = []
    while n_cur > 1:
        parts_of = np.bincount(root, minlength=n_cur)
        big = int(np.argmax(np.bincount(root, weights=size0, minlength=n_cur)))
        # the original components of every current one but the largest, by current one
        parts = np.argsort(root, kind="stable")
        parts = parts[root[parts] != big].astype(np.int64)
        own_of = np.delete(np.arange(n_cur, dtype=np.int32), big)
        cptr = csr.offsets(np.delete(parts_of, big))
        nq = len(own_of)
        best = np.empty(nq, np.float64)
        pair = np.empty((nq, 2), np.int64)
        clear = np.empty(nq, np.int32)
        KB.nearest_foreign(cptr, parts, pstart, grouped, own_of, lab0, root, box_label,
                           sorted_pts, *args, leaf_at, parent, lb, best, pair, clear)
        hits, which = pair[clear == 1], np.flatnonzero(clear == 1)
        unclear = np.flatnonzero(clear == 0)
        if len(unclear):  # every pair within the margin, the exact order picks
            sub_ptr, sub = _members_of(unclear, cptr, parts, pstart, grouped)
            walk = (root[lab0], box_label, sorted_pts, *args)
            more = _foreign_within(KB, sub_ptr, sub, best[unclear], walk)
            hits = np.concatenate([hits, more[0]])
            which = np.concatenate([which, unclear[more[1]]])
        u, v = order[hits[:, 0]], order[hits[:, 1]]
        lo, hi = np.minimum(u, v), np.maximum(u, v)
        length = _lengths(points, np.stack([lo, hi], axis=1))
        pick = np.lexsort((hi, lo, length, which))
        first = np.ones(len(pick), bool)
        first[1:] = which[pick][1:] != which[pick][:-1]
        key = np.unique(lo[pick[first]] * len(order) + hi[pick[first]])  # rows, in order
        e = np.stack([key // len(order), key % len(order)], axis=1)
        chosen.append(e)
        ce = root[label[e]]
        m = coo_matrix((np.ones(len(e), np.int8), (ce[:, 0], ce[:, 1])), shape=(n_cur, n_cur))
        n_cur, merged = connected_components(m, directed=False)
        root = merged[root].astype(np.int32)
        if n_cur > 1:
            box_label = np.empty(len(vs), np.int32)
            KB.box_labels_mapped(lab0, root, base, args[2], args[3], children, args[4],
                                 box_label)
    return np.concatenate(chosen) if chosen else np.zeros((0, 2), np.int64)


def _members_of(ts, cptr, parts, pstart, grouped):
    """CSR offsets and sorted positions of the queried components ``ts`` (each the original
    components ``parts[cptr[t]:cptr[t + 1]]``, held at ``grouped[pstart[c]:pstart[c + 1]]``)."""
    own = parts[np.concatenate([np.arange(cptr[t], cptr[t + 1]) for t in ts])]
    size = pstart[own + 1] - pstart[own]
    at = csr.offsets(size)
    sub = grouped[np.repeat(pstart[own] - at[:-1], size) + np.arange(int(at[-1]))]
    per = np.add.reduceat(size, csr.offsets(cptr[ts + 1] - cptr[ts])[:-1])
    return csr.offsets(per), np.ascontiguousarray(sub, np.int32)


def _foreign_within(KB, sub_ptr, sub, best, walk_args):
    """The pairs (sorted positions) within the rounding margin of ``best`` out of the
    components whose sorted positions are ``sub[sub_ptr[t]:sub_ptr[t + 1]]``, and the index
    t of each (``walk_args``: current labels per position, box labels, points, tree)."""
    walk = (sub_ptr, sub, *walk_args)
    bound = best * (1 + KB.REL) + KB.ABS
    n = len(sub_ptr) - 1
    counts = np.zeros(n, np.int64)
    hits = np.zeros((1, 2), np.int64)
    KB.foreign_pairs(*walk, bound, 0, sub_ptr, counts, hits)
    start = csr.offsets(counts)
    hits = np.zeros((max(int(start[-1]), 1), 2), np.int64)
    KB.foreign_pairs(*walk, bound, 1, start, counts, hits)
    return hits[: int(start[-1])], np.repeat(np.arange(n), counts)


def _union_find(n):
    """``find`` and ``union`` (True when it joined two sets) over ``n`` elements."""
    parent = np.arange(n)

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    def union(a, b):
        ra, rb = find(a), find(b)
        if ra == rb:
            return False
        parent[ra] = rb
        return True

    return find, union


def _box_gap(p, lo, hi):
    """Distance of points ``p`` (M, 2) to the box [lo, hi]."""
    g = np.maximum(np.maximum(lo - p, p - hi), 0.0)
    return np.hypot(g[..., 0], g[..., 1])


def _bridge_pairs(points: np.ndarray, label: np.ndarray, n_comp: int) -> np.ndarray:
    """The ``"pairs"`` route of :func:`bridge_edges`."""
    import heapq

    from scipy.spatial import cKDTree

    # int16 keys: numpy's stable sort is then a radix sort
    order = np.argsort(label.astype(np.int16 if n_comp < 2**15 else np.int64), kind="stable")
    starts = np.concatenate([[0], np.cumsum(np.bincount(label, minlength=n_comp))[:-1]])
    members = np.split(order, starts[1:])
    grouped = _take_rows(points, order)
    lo = np.minimum.reduceat(grouped, starts, axis=0)
    hi = np.maximum.reduceat(grouped, starts, axis=0)

    # Relative slack that covers the rounding of hypot, of the box gaps and of the k-d tree's
    # own distances: bounds are lowered by it, search radii raised.
    slack = 1e-9

    def part(c):
        return grouped[starts[c]:starts[c] + len(members[c])]

    def exact(c, d):
        """The shortest edge (length, lower id, higher id) between components c and d.

        Only points whose gap to the other component's box is within ``reach`` (the distance
        of one pair, an upper bound) can be on it: the k-d tree holds only those of the larger
        component, the queries come only from those of the smaller."""
        q, t = (c, d) if len(members[c]) <= len(members[d]) else (d, c)
        pq, pt = part(q), part(t)
        gap_q = _box_gap(pq, lo[t], hi[t])
        a = pq[np.argmin(gap_q)]
        d0 = float(np.sqrt(np.min((pt[:, 0] - a[0]) ** 2 + (pt[:, 1] - a[1]) ** 2)))
        reach = d0 * (1 + slack) + 1e-300
        near_q = np.flatnonzero(gap_q <= reach)
        near_t = np.flatnonzero(_box_gap(pt, lo[q], hi[q]) <= reach * (1 + slack))
        tree = cKDTree(pt[near_t], balanced_tree=False, compact_nodes=False)
        dist, _ = tree.query(pq[near_q], distance_upper_bound=reach * (1 + 2 * slack))
        best = dist.min()
        near = near_q[dist <= best * (1 + slack)]
        hits = tree.query_ball_point(pq[near], best * (1 + 4 * slack) + 1e-300)
        u = np.repeat(members[q][near], [len(h) for h in hits])
        v = members[t][near_t[np.concatenate([np.asarray(h, np.int64) for h in hits])]]
        e = np.stack([np.minimum(u, v), np.maximum(u, v)], axis=1)
        length = _lengths(points, e)
        i = np.lexsort((e[:, 1], e[:, 0], length))[0]
        return float(length[i]), int(e[i, 0]), int(e[i, 1])

    ci, di = np.triu_indices(n_comp, 1)
    glo = np.maximum(lo[di] - hi[ci], lo[ci] - hi[di])
    bound = np.hypot(*np.maximum(glo, 0.0).T) * (1 - slack)
    # (length, exact?, lower id, higher id, c, d): at equal lengths bounds pop first.
    heap = [(b, 0, 0, 0, c, d) for b, c, d in zip(bound.tolist(), ci.tolist(), di.tolist())]
    heapq.heapify(heap)
    find, union = _union_find(n_comp)
    chosen = []
    while heap and len(chosen) < n_comp - 1:
        length, is_exact, u, v, c, d = heapq.heappop(heap)
        if find(c) == find(d):
            continue
        if is_exact:
            union(c, d)
            chosen.append((u, v))
        else:
            length, u, v = exact(c, d)
            heapq.heappush(heap, (length, 1, u, v, c, d))
    return np.asarray(chosen, dtype=np.int64).reshape(-1, 2)


def bridged_edges(K, work, groups, gstart, gend, order, adjacent, isolated, label, connect,
                  info, tree=None):
    """A stable FMN's sorted edges and kinds: full cliques (``groups`` with ranges
    ``gstart:gend`` of ``order``), ``adjacent`` and ``isolated`` edges, and, for
    ``connect="bridge"``, the bridges over the components ``label`` (their count goes in
    ``info``; found on ``tree``, whose working vertices are ``work``, when given); also the
    time after the bridges."""
    bridges = np.zeros((0, 2), np.int64)
    if connect == "bridge" and info["components_paper"] > 1:
        bridges = bridge_edges(work, label, tree=tree)
        info["n_bridge_edges"] = len(bridges)
    t4 = time.perf_counter()
    # The rules give disjoint edge sets (adjacent edges join different cliques, an isolated one
    # a vertex without other edges, bridges different components): no de-duplication needed.
    other = np.concatenate([adjacent, isolated, bridges])
    other_kinds = np.concatenate([np.full(len(adjacent), Kind.ADJACENT, np.int8),
                                  np.full(len(isolated), Kind.ISOLATED, np.int8),
                                  np.full(len(bridges), Kind.BRIDGE, np.int8)])
    edges, kinds = _assemble(K, len(work), groups, gstart, gend, order, other, other_kinds)
    return edges, kinds, t4

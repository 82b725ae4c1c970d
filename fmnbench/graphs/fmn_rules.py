"""Fast multipole networks (paper §4) assembled from the quad-tree.

Rules, each edge labelled with the first rule that produces it:

1. ``clique``: every pair of vertices in the same leaf (``clique="full"``, the paper's); §4's
   restricted variants keep the leaf connected with fewer edges: ``"star"`` (every vertex to the
   leaf's vertex nearest the leaf centre, ties to the lowest id), ``"mst"`` (the Euclidean MST
   of the leaf's vertices, ties broken by (squared length, lower id, higher id)) or
   ``"gabriel"`` (the Gabriel graph of the leaf's vertices, closed disks, repeated points as in
   :mod:`fmnbench.graphs.proximity`); all labelled ``clique``;
2. ``adjacent``: for every pair of adjacent leaves that both hold vertices, their closest pair;
   ``adjacency`` says which leaves are adjacent: ``"touching"`` (default: the closed squares
   touch, corners included, any level), ``"edge"`` (they share a side segment of positive
   length) or ``"colleague"`` (touching and on the same level);
3. ``isolated``: every vertex still without an edge gets one to its nearest other vertex;
4. ``bridge`` (ours; ``connect="bridge"``): while several components remain, the shortest
   edge between two different components (Kruskal over components), so the result is
   connected with the least added length. ``connect="paper"`` stops after rule 3.

Rule 4 exists because the paper's claim "by construction, FMN is connected" fails when
vertex-free regions separate clusters. The minimum-length edge across any cut is a Gabriel,
hence Delaunay, edge, so Kruskal over Delaunay edges between components is exact.
"""

from __future__ import annotations

import time

import numpy as np

from ..core import csr, runtime
from ..core.graph import Graph, Kind, canonical_edges
from ..core.validate import as_points, check_choice, check_instance
from ..tree.build import QuadTree, quadtree, sorted_work_vertices
from ..tree.stable import check_split_hysteresis, stable_quadtree
from .fmn_bridges import (  # noqa: F401 (re-exported: rule 4 lives there)
    PAIRS_MAX_COMPONENTS,
    PAIRS_MIN_POINTS,
    bridge_edges,
    bridged_edges,
)
from .fmn_parts import (  # noqa: F401 (re-exported: the rules' parts live there)
    MAX_EDGES,
    _assemble,
    _check_found,
    _lengths,
    _take_rows,
    group_components,
    keep_previous_adjacent,
    nearest_others,
)

#: The stable FMN's cliques (see :func:`fmn`).
STABLE_CLIQUES = ("follow", "grid")

#: The readings of "adjacent leaf boxes" (rule 2).
ADJACENCY_READINGS = ("touching", "edge", "colleague")

#: The edges inside a leaf (rule 1).
CLIQUE_VARIANTS = ("full", "star", "mst", "gabriel")

#: Leaves of more vertices than this get their Gabriel graph from
#: :func:`fmnbench.graphs.proximity.gabriel_edges` instead of the brute-force test (cubic in
#: the size).
GABRIEL_BRUTE_MAX = 48

#: The stable FMN's default split hysteresis (see :func:`fmn`).
DEFAULT_SPLIT_HYSTERESIS = 2

#: The largest stable-FMN hysteresis h: a vertex keeps its clique while it lies in the box grown
#: by h times its side on every side, so h = 1 already lets it stray a whole side away (a box
#: three sides wide); larger h would keep cliques of vertices that are no longer neighbours.
HYSTERESIS_MAX = 1.0



def fmn(
    points,
    eps: float = 0.5e-3,
    leaf_size: int | None = None,
    extra_points=None,
    connect: str = "bridge",
    tree: QuadTree | None = None,
    adjacency: str = "touching",
    clique: str = "full",
    previous: Graph | None = None,
    hysteresis: float = 0.0,
    split_hysteresis: int = DEFAULT_SPLIT_HYSTERESIS,
    cliques: str = "follow",
) -> Graph:
    """The fast multipole network of ``points``.

    Parameters
    ----------
    points : (N, 2) vertex positions (robots).
    eps, leaf_size, extra_points : quad-tree parameters (see :func:`fmnbench.quadtree`).
    connect : ``"bridge"`` (default, always connected) or ``"paper"`` (rules 1-3 only).
    tree : a tree already built with these points as vertices (e.g. by the FMM); reused.
    adjacency : which leaves rule 2 links: ``"touching"`` (default), ``"edge"`` or
        ``"colleague"`` (see the module notes).
    clique : the edges inside a leaf: ``"full"`` (default), ``"star"``, ``"mst"`` or
        ``"gabriel"`` (see the module notes).
    previous, hysteresis : the stable FMN (off by default: ``previous=None`` or
        ``hysteresis=0`` give exactly the plain FMN; ``hysteresis`` lies in ``[0,
        HYSTERESIS_MAX]``, i.e. [0, 1]). ``previous`` is the FMN of the same
        robots one step earlier; see :func:`stable_fmn_edges` for the rules. Unless
        ``tree`` is given, the stable FMN builds its tree with
        :func:`fmnbench.tree.stable_quadtree` from the tree of ``previous``: the root tracks
        the robots' mean displacement, and boxes split with hysteresis
        ``split_hysteresis`` (an integer from 0 to 64; a previous leaf splits above ``leaf_size +
        split_hysteresis`` vertices, a previously split box merges at or below ``max(leaf_size
        - split_hysteresis, 1)``; default 2), departures from FMMLIB2D's rules that keep the
        leaves still. ``split_hysteresis`` is validated always and used only by the stable
        FMN; a non-integer or negative value raises ValueError.
    cliques : the stable FMN's cliques: ``"follow"`` (default; each clique's box moves with
        its members, :mod:`fmnbench.graphs.fmn_follow`; touching adjacency only) or
        ``"grid"`` (cliques are leaves of the tree, :func:`stable_fmn_edges`).

    The rules run in the tree's working frame (an exact power-of-two scaling, see
    :func:`fmnbench.core.validate.frame_of`), so the edges are identical under rescaling the points
    by 2**k and under exact translations.

    Returns a :class:`Graph` with ``kinds`` and ``meta`` holding the tree, the component count
    after the paper's rules (``components_paper``) and the stage timings.
    """
    check_choice(connect, ("bridge", "paper"), "connect")
    check_choice(adjacency, ADJACENCY_READINGS, "adjacency")
    check_choice(clique, CLIQUE_VARIANTS, "clique")
    check_choice(cliques, STABLE_CLIQUES, "cliques")
    hysteresis = check_hysteresis(hysteresis)
    stable = previous is not None and hysteresis > 0
    if stable:
        check_instance(previous, Graph, "previous", "fmnbench.Graph (or None)")
        if clique != "full":
            raise ValueError("the stable FMN (previous=, hysteresis > 0) keeps full cliques")
        if cliques == "follow" and adjacency != "touching":
            raise ValueError("the stable FMN with following cliques reads adjacency as "
                             "'touching' (cliques='grid' takes the other readings)")
    split_hysteresis = check_split_hysteresis(split_hysteresis)
    t0 = time.perf_counter()
    if tree is None and stable:
        prev_tree = previous.meta.get("tree") if isinstance(previous.meta, dict) else None
        prev_tree = prev_tree if isinstance(prev_tree, QuadTree) else None
        if prev_tree is not None and len(prev_tree.vertices) != previous.n_nodes:
            prev_tree = None
        n_points = len(as_points(points, "points"))
        if previous.n_nodes != n_points:
            raise ValueError(f"previous has {previous.n_nodes} vertices; points have "
                             f"{n_points}")
        tree = stable_quadtree(points, prev_tree, split_hysteresis, leaf_size=leaf_size,
                               eps=eps, extra_points=extra_points)
    elif tree is None:
        tree = quadtree(points, leaf_size=leaf_size, eps=eps, extra_points=extra_points)
    else:
        check_instance(tree, QuadTree, "tree", "fmnbench.QuadTree (or None)")
        pts = as_points(points, "points")
        if pts is not tree.vertices and (pts.shape != tree.vertices.shape
                                         or not np.array_equal(pts, tree.vertices)):
            raise ValueError("tree was built on other vertices than points")
    t1 = time.perf_counter()
    if stable and cliques == "follow":
        from .fmn_follow import follow_fmn_edges

        edges, kinds, info = follow_fmn_edges(tree, previous, hysteresis, connect=connect)
    elif stable:
        edges, kinds, info = stable_fmn_edges(tree, previous, hysteresis, connect=connect,
                                              adjacency=adjacency)
    else:
        edges, kinds, info = fmn_edges(tree, connect=connect, adjacency=adjacency,
                                       clique=clique)
    t2 = time.perf_counter()
    # The stages of fmn_edges go into the same flat dict as the tree and total edge times.
    timings = {"tree": t1 - t0, "edges": t2 - t1, **info.pop("timings")}
    meta = {**info, "timings": timings, "tree": tree, "connect": connect}
    if stable:
        meta["split_hysteresis"] = split_hysteresis
        meta["cliques"] = cliques
    if adjacency != "touching":
        meta["adjacency"] = adjacency
    if clique != "full":
        meta["clique"] = clique
    return Graph(tree.vertices, edges, kinds, "FMN", meta)


def check_hysteresis(h, name: str = "hysteresis") -> float:
    """The stable FMN's hysteresis as a float in ``[0, HYSTERESIS_MAX]`` (0: off), or a
    one-line ValueError naming ``name``."""
    try:
        value = float(h)
    except (TypeError, ValueError):
        value = float("nan")
    if isinstance(h, bool) or not 0 <= value <= HYSTERESIS_MAX:
        raise ValueError(f"{name} must be a number from 0 to {HYSTERESIS_MAX:g} (0: off; the "
                         f"stable FMN is tuned at 0.25); got {h!r}")
    return value


def fmn_edges(tree: QuadTree, connect: str = "bridge", adjacency: str = "touching",
              clique: str = "full"):
    """Edge list (E, 2), kind codes (E,) and info for the FMN of ``tree``'s vertices."""
    runtime.ensure_init()
    from ..kernels import fmn as K

    n = len(tree.vertices)
    t0 = time.perf_counter()
    work = tree.work_vertices
    order = tree.vertex_order
    sorted_pts = sorted_work_vertices(tree)  # (the FMM's targets, when it made the tree)
    is_leaf = _leaf_mask(tree)
    leaves = np.flatnonzero(is_leaf).astype(np.int32)
    vs, ve = tree.vertex_start, tree.vertex_end

    # Rule 1 (leaf cliques) is generated while the rows are assembled; check its size now.
    k = (ve[leaves] - vs[leaves]).astype(np.int64)
    total = int((k * (k - 1) // 2).sum())
    if total > MAX_EDGES:
        raise ValueError(
            f"the leaf cliques would have {total} edges; the input has too many coincident "
            "points (or a leaf_size far too large) for an FMN"
        )
    leaf_map = []

    def leaf_of():  # the leaf of each vertex, made when needed (isolated vertices, bridges)
        if not leaf_map:
            leaf_map.append(np.empty(n, dtype=np.int32))
            leaf_map[0][order] = np.repeat(leaves, k)  # leaves in pre-order cover the order
        return leaf_map[0]

    t1 = time.perf_counter()

    # Rule 2: closest pair of each pair of adjacent leaves that both hold vertices.
    pairs, adjacent = _closest_adjacent(K, tree, adjacency, sorted_pts)
    nvb = ve - vs
    t2 = time.perf_counter()

    # Rule 3: vertices still without an edge: alone in a leaf with no vertex-holding neighbour.
    linked = np.zeros(tree.n_boxes, bool)
    linked[pairs.ravel()] = True
    lonely_leaves = leaves[(nvb[leaves] == 1) & ~linked[leaves]] if n > 1 else leaves[:0]
    lonely = np.ascontiguousarray(vs[lonely_leaves], dtype=np.int32)
    isolated = np.zeros((0, 2), np.int64)
    if len(lonely):
        nearest = np.zeros(len(lonely), np.int64)
        K.nearest_vertex(lonely, sorted_pts, order, np.ascontiguousarray(tree.work_center),
                         np.ascontiguousarray(tree.work_side), vs, ve,
                         is_leaf.astype(np.int32), tree.skip, nearest)
        _check_found(nearest, "nearest vertex")
        # Two isolated vertices may pick each other: keep one copy.
        isolated = canonical_edges(np.stack([order[lonely], nearest], axis=1))[0]
    t3 = time.perf_counter()

    # Components on the leaf graph: a leaf's vertices are one clique, so leaves stand for them.
    n_comp, box_label = _box_components(
        tree, pairs, leaf_of()[isolated] if len(isolated) else isolated, leaves)
    info = {"components_paper": n_comp, "n_bridge_edges": 0}
    bridges = np.zeros((0, 2), np.int64)
    if connect == "bridge" and n_comp > 1:
        bridges = bridge_edges(work, box_label[leaf_of()], tree=tree)
        info["n_bridge_edges"] = len(bridges)
    t4 = time.perf_counter()

    # The rules give disjoint edge sets, so the sorted rows need no de-duplication. A
    # restricted clique goes in with the other rules' edges and the rows generate none.
    inner = np.zeros((0, 2), np.int64)
    if clique != "full":
        inner = clique_edges(tree, clique, sorted_pts)
    other = np.concatenate([inner, adjacent, isolated, bridges])
    other_kinds = np.concatenate([np.full(len(inner), Kind.CLIQUE, np.int8),
                                  np.full(len(adjacent), Kind.ADJACENT, np.int8),
                                  np.full(len(isolated), Kind.ISOLATED, np.int8),
                                  np.full(len(bridges), Kind.BRIDGE, np.int8)])
    edges, kinds = _assemble(K, n, leaves, vs, ve, order, other, other_kinds,
                             cliques=clique == "full")
    t5 = time.perf_counter()
    info["timings"] = dict(prepare=t1 - t0, adjacent=t2 - t1, isolated=t3 - t2, bridge=t4 - t3,
                           assemble=t5 - t4)
    return edges, kinds, info


def leaf_keys(level, ix, iy) -> np.ndarray:
    """One int64 per box (level, ix, iy): boxes of lower levels first, then row-major."""
    lev = np.asarray(level, np.int64)
    return (np.left_shift(1, 2 * lev) - 1) // 3 + np.asarray(ix, np.int64) * np.left_shift(
        1, lev) + np.asarray(iy, np.int64)


def membership_of(graph: Graph) -> np.ndarray:
    """The clique key (:func:`leaf_keys`) of every vertex of an FMN: ``meta["membership"]``
    for a stable FMN, else the key of the vertex's leaf in ``meta["tree"]``."""
    if "membership" in graph.meta:
        return np.asarray(graph.meta["membership"])
    tree = graph.meta.get("tree")
    if not isinstance(tree, QuadTree):
        raise ValueError("previous must be an FMN (its meta holds the tree or membership)")
    leaf = tree.leaf_of_vertex()
    return leaf_keys(tree.level[leaf], tree.ix[leaf], tree.iy[leaf])


def stable_fmn_edges(tree: QuadTree, previous: Graph, h: float, connect: str = "bridge",
                     adjacency: str = "touching"):
    """Edges, kinds and info of the stable FMN with grid cliques (``cliques="grid"``; the
    default, following cliques, is :mod:`fmnbench.graphs.fmn_follow`) of ``tree``'s vertices
    given the FMN
    ``previous`` of the same robots one step earlier, with hysteresis ``h > 0``. The rules
    are the plain FMN's with a vertex's leaf replaced by its *clique*, a leaf of ``tree``:

    1. *sticky membership*: a vertex keeps its previous clique's leaf box, identified by
       (level, ix, iy) (mapped through :attr:`QuadTree.previous_root` when the tree's
       root tracks the previous one), while that box is a leaf of the new tree and the vertex
       lies inside it grown by ``h`` times its side on every side; otherwise its clique is
       its leaf (also when its previous key is -1: no previous clique). Cliques are full,
       labelled ``clique``;
    2. *sticky adjacency*: for each pair of adjacent leaves (the ``adjacency`` reading) whose
       cliques both hold vertices, one edge between the two cliques: the shortest previous
       ``adjacent`` edge joining them if its length is within ``(1 + h)`` of the cliques'
       closest pair, else that closest pair;
    3. ``isolated``: a vertex alone in its clique with no adjacent edge gets one to its
       nearest other vertex;
    4. ``bridge`` (``connect="bridge"``): as the plain FMN, over the components of 1-3.

    With every vertex in its own leaf's clique and no previous adjacent edge kept, these are
    the plain FMN's rules. The result's ``meta["membership"]`` holds each vertex's clique key
    (:func:`leaf_keys`), for the next step.
    """
    runtime.ensure_init()
    from ..kernels import fmn as K
    from ..tree.build import MAX_LEVEL, boxes_of_keys, remap_boxes

    n = len(tree.vertices)
    if previous.n_nodes != n:
        raise ValueError(f"previous has {previous.n_nodes} vertices; points have {n}")
    t0 = time.perf_counter()
    work = tree.work_vertices
    leaves = tree.leaves
    leaf_of = tree.leaf_of_vertex()
    key_of_box = leaf_keys(tree.level, tree.ix, tree.iy)

    # 1. sticky membership: the clique (a leaf of tree) of every vertex
    prev_key = membership_of(previous)
    root_box = tree.previous_root
    if root_box is not None and tuple(root_box) != (0, 0, 0) and n:
        none = prev_key < 0  # a vertex without a previous clique (e.g. it just appeared)
        lev, bx, by, valid = remap_boxes(*boxes_of_keys(np.where(none, 0, prev_key)), root_box)
        # the old root itself (after a centred doubling) and boxes pushed below the depth cap
        # are no boxes of the new tree (key -1: no match)
        gone = ~valid | (lev > MAX_LEVEL) | none
        prev_key = np.where(gone, -1, leaf_keys(np.where(gone, 0, lev), bx, by))
    member_leaf = leaf_of
    if n:
        lkeys = key_of_box[leaves]
        srt = np.argsort(lkeys)
        at = np.minimum(np.searchsorted(lkeys, prev_key, sorter=srt), len(lkeys) - 1)
        box = leaves[srt[at]]
        exists = lkeys[srt[at]] == prev_key
        side = tree.work_side[box]
        lo = tree.work_root_center - tree.work_root_side / 2
        x0 = lo[0] + tree.ix[box] * side - h * side
        y0 = lo[1] + tree.iy[box] * side - h * side
        inside = ((work[:, 0] >= x0) & (work[:, 0] <= x0 + (1 + 2 * h) * side)
                  & (work[:, 1] >= y0) & (work[:, 1] <= y0 + (1 + 2 * h) * side))
        member_leaf = np.where(exists & inside, box, leaf_of).astype(np.int32)
    member = key_of_box[member_leaf]
    # the cliques as ranges of vertices sorted by clique, like a tree's leaves
    morder = np.argsort(member_leaf, kind="stable").astype(np.int64)
    count = np.bincount(member_leaf, minlength=tree.n_boxes)
    mend = np.cumsum(count).astype(np.int32)
    mstart = (mend - count).astype(np.int32)
    msorted = np.ascontiguousarray(work[morder])
    total = int((count * (count - 1) // 2).sum())
    if total > MAX_EDGES:
        raise ValueError(
            f"the cliques would have {total} edges; the input has too many coincident points "
            "(or a leaf_size far too large) for an FMN")
    t1 = time.perf_counter()

    # 2. closest pairs of adjacent cliques, or a previous adjacent edge within (1 + h)
    pairs = adjacent_pairs(tree, adjacency)
    pairs = pairs[(count[pairs[:, 0]] > 0) & (count[pairs[:, 1]] > 0)].astype(np.int32)
    adjacent = np.zeros((len(pairs), 2), np.int64)
    if len(pairs):
        K.closest_pairs(np.ascontiguousarray(pairs), mstart, mend, msorted, morder, adjacent)
        _check_found(adjacent, "closest pair")
        keep_previous_adjacent(adjacent, pairs, tree.n_boxes, member_leaf, previous, work, h)
    t2 = time.perf_counter()

    # 3. vertices alone in their clique, whose clique has no adjacent edge
    linked = np.zeros(tree.n_boxes, bool)
    linked[pairs.ravel()] = True
    lonely_leaves = leaves[(count[leaves] == 1) & ~linked[leaves]] if n > 1 else leaves[:0]
    lonely_ids = morder[mstart[lonely_leaves]]
    isolated = nearest_others(K, tree, lonely_ids)
    t3 = time.perf_counter()

    # 4. bridges over the components of rules 1-3 (cliques stand for their vertices)
    n_comp, label = group_components(tree.n_boxes, member_leaf, pairs, isolated)
    info = {"components_paper": n_comp, "n_bridge_edges": 0, "hysteresis": h,
            "membership": member, "n_sticky_members": int((member_leaf != leaf_of).sum())}
    edges, kinds, t4 = bridged_edges(K, work, leaves, mstart, mend, morder, adjacent, isolated,
                                     label, connect, info, tree=tree)
    t5 = time.perf_counter()
    info["timings"] = dict(prepare=t1 - t0, adjacent=t2 - t1, isolated=t3 - t2, bridge=t4 - t3,
                           assemble=t5 - t4)
    return edges, kinds, info


def clique_edges(tree: QuadTree, clique: str, sorted_pts: np.ndarray | None = None) -> np.ndarray:
    """(E, 2) vertex-id pairs of the restricted leaf cliques (``star``, ``mst``, ``gabriel``).

    Leaves are processed by size class (all leaves of k vertices together, as (L, k) arrays of
    their vertices sorted by id), in the working frame.
    """
    if sorted_pts is None:
        sorted_pts = np.ascontiguousarray(tree.work_vertices[tree.vertex_order])
    leaves = tree.leaves
    vs = tree.vertex_start[leaves].astype(np.int64)
    k_of = (tree.vertex_end[leaves] - vs).astype(np.int64)
    centre = tree.work_center[leaves] if clique == "star" else None
    out = []
    for k in np.unique(k_of[k_of > 1]).tolist():
        sel = np.flatnonzero(k_of == k)
        # A bounded number of pairs per chunk keeps the (L, k, k) arrays small.
        step = max(1, 2_000_000 // (k * k * (k if clique == "gabriel" else 1)))
        for c0 in range(0, len(sel), step):
            rows = sel[c0:c0 + step]
            pos = vs[rows, None] + np.arange(k)
            ids = tree.vertex_order[pos]
            o = np.argsort(ids, axis=1, kind="stable")
            ids = np.take_along_axis(ids, o, axis=1)
            p = sorted_pts[np.take_along_axis(pos, o, axis=1)]
            if clique == "star":
                out.append(_star(ids, p, centre[rows]))
            elif clique == "mst":
                out.append(_prim(ids, p))
            else:
                out.append(_gabriel(ids, p))
    return np.concatenate(out) if out else np.zeros((0, 2), np.int64)


def _star(ids, p, centre):
    """Every vertex to the one nearest ``centre`` (ids sorted per row: argmin takes the lowest
    id among equally near ones)."""
    d = p - centre[:, None, :]
    hub = np.argmin(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1], axis=1)
    n, k = ids.shape
    leaf = np.repeat(np.arange(n), k)
    spoke = np.tile(np.arange(k), n)
    keep = spoke != hub[leaf]
    return np.stack([ids[leaf, hub[leaf]], ids[leaf, spoke]], axis=1)[keep]


def _d2(p, q):
    d = p - q
    return d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]


def _prim(ids, p):
    """Prim's algorithm on every row at once. Edges are totally ordered by (squared length,
    lower id, higher id), so the MST is unique and equals Kruskal's in that order."""
    n, k = ids.shape
    r = np.arange(n)
    inside = np.zeros((n, k), bool)
    inside[:, 0] = True
    kd = _d2(p, p[:, :1])
    par = np.zeros((n, k), np.int64)
    big = np.iinfo(np.int64).max
    out = np.empty((n, k - 1, 2), np.int64)
    for s in range(k - 1):
        kp = ids[r[:, None], par]
        lo, hi = np.minimum(ids, kp), np.maximum(ids, kp)
        d = np.where(inside, np.inf, kd)
        m = d == d.min(axis=1, keepdims=True)
        m &= ~inside
        lo_m = np.where(m, lo, big)
        m &= lo_m == lo_m.min(axis=1, keepdims=True)
        hi_m = np.where(m, hi, big)
        m &= hi_m == hi_m.min(axis=1, keepdims=True)
        j = np.argmax(m, axis=1)
        out[:, s, 0], out[:, s, 1] = ids[r, par[r, j]], ids[r, j]
        inside[r, j] = True
        nd = _d2(p, p[r, j][:, None, :])
        nlo, nhi = np.minimum(ids, ids[r, j][:, None]), np.maximum(ids, ids[r, j][:, None])
        better = (nd < kd) | ((nd == kd) & ((nlo < lo) | ((nlo == lo) & (nhi < hi))))
        better &= ~inside
        kd = np.where(better, nd, kd)
        par = np.where(better, j[:, None], par)
    return out.reshape(-1, 2)


def _gabriel(ids, p):
    """Gabriel edges of every row: distinct locations represented by their lowest id, a pair
    of representatives kept iff no other representative w has (u - w)·(v - w) <= 0, every
    further copy joined to its representative (as
    :func:`fmnbench.graphs.proximity.gabriel_edges`)."""
    n, k = ids.shape
    if k > GABRIEL_BRUTE_MAX:
        from .proximity import gabriel_edges

        return np.concatenate([row[gabriel_edges(q)] for row, q in zip(ids, p)])
    same = (p[:, :, None, :] == p[:, None, :, :]).all(axis=-1)
    rep = np.argmax(same, axis=2)  # first (lowest id) location equal to each vertex
    is_rep = rep == np.arange(k)
    a = p[:, :, None, None, :] - p[:, None, None, :, :]  # u - w, indexed [u, ., w]
    b = p[:, None, :, None, :] - p[:, None, None, :, :]  # v - w, indexed [., v, w]
    dot = a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]  # (n, u, v, w)
    w_counts = is_rep[:, None, None, :] & (dot <= 0)
    eye = np.eye(k, dtype=bool)
    w_counts &= ~eye[None, :, None, :] & ~eye[None, None, :, :]
    ok = ~w_counts.any(axis=3) & is_rep[:, :, None] & is_rep[:, None, :]
    ok &= np.triu(np.ones((k, k), bool), 1)[None]
    leaf, u, v = np.nonzero(ok)
    pairs = np.stack([ids[leaf, u], ids[leaf, v]], axis=1)
    leaf, c = np.nonzero(~is_rep)
    copies = np.stack([ids[leaf, rep[leaf, c]], ids[leaf, c]], axis=1)
    return np.concatenate([pairs, copies])


def adjacent_pairs(tree: QuadTree, adjacency: str = "touching") -> np.ndarray:
    """(P, 2) pairs a < b of leaves adjacent under the reading ``adjacency``, sorted.

    The tree's touching pairs filtered exactly on the integer box coordinates: both boxes are
    put on the finer level's grid, where box b spans ``[ix * 2**(L - level), (ix + 1) *
    2**(L - level)]``; leaves never overlap, so touching squares share a side segment of positive
    length iff their x or their y extents overlap by more than zero.
    """
    pairs = tree.adjacent_leaf_pairs()
    if adjacency == "touching" or len(pairs) == 0:
        return pairs
    lev = tree.level.astype(np.int64)
    la, lb = lev[pairs[:, 0]], lev[pairs[:, 1]]
    if adjacency == "colleague":
        return pairs[la == lb]
    top = np.maximum(la, lb)
    sa, sb = np.left_shift(1, top - la), np.left_shift(1, top - lb)

    def overlap(c):
        a0, b0 = c[pairs[:, 0]].astype(np.int64) * sa, c[pairs[:, 1]].astype(np.int64) * sb
        return np.minimum(a0 + sa, b0 + sb) - np.maximum(a0, b0)

    return pairs[(overlap(tree.ix) > 0) | (overlap(tree.iy) > 0)]


#: :func:`_held_touching_pairs` takes the kernel for adjacency CSRs of at least this many
#: entries, NumPy below.
HELD_PAIRS_KERNEL_MIN = 50_000


def _held_touching_pairs(tree: QuadTree) -> np.ndarray:
    """``adjacent_pairs(tree)`` restricted to leaves that both hold vertices, as int32 (the
    same rows in the same order, built from the adjacency CSR without int64 copies)."""
    from ..kernels import fmn as K

    nvb = np.ascontiguousarray(tree.vertex_end - tree.vertex_start, dtype=np.int32)
    ptr = np.ascontiguousarray(tree.adjacent_ptr, dtype=np.int64)
    idx = tree.adjacent_idx
    if len(idx) == 0:
        return np.zeros((0, 2), np.int32)
    if len(idx) < HELD_PAIRS_KERNEL_MIN:  # few rows: NumPy costs less than two launches
        b = np.repeat(np.arange(tree.n_boxes, dtype=np.int32), np.diff(ptr))
        c = np.asarray(idx, np.int32)
        keep = (b < c) & (nvb[b] > 0) & (nvb[c] > 0)
        return np.ascontiguousarray(np.stack([b[keep], c[keep]], axis=1))
    idx = np.ascontiguousarray(idx, dtype=np.int32)
    counts = np.empty(tree.n_boxes, np.int64)
    dummy = np.zeros((1, 2), np.int32)
    K.held_pairs(ptr, idx, nvb, 0, ptr, counts, dummy)
    start = csr.offsets(counts)
    pairs = np.empty((int(start[-1]), 2), np.int32)
    if len(pairs):
        K.held_pairs(ptr, idx, nvb, 1, start, counts, pairs)
    return pairs


def _closest_adjacent(K, tree: QuadTree, adjacency: str, sorted_pts: np.ndarray):
    """Rule 2's leaf pairs (both holding vertices) and the closest pair of each."""
    vs, ve = tree.vertex_start, tree.vertex_end
    if adjacency == "touching":
        pairs = _held_touching_pairs(tree)
    else:
        pairs = adjacent_pairs(tree, adjacency)
        nvb = ve - vs
        pairs = pairs[(nvb[pairs[:, 0]] > 0) & (nvb[pairs[:, 1]] > 0)].astype(np.int32)
    adjacent = np.empty((len(pairs), 2), np.int64)
    if len(pairs):
        K.closest_pairs(np.ascontiguousarray(pairs), vs, ve, sorted_pts, tree.vertex_order,
                        adjacent)
        _check_found(adjacent, "closest pair")
    return pairs, adjacent


def _leaf_mask(tree: QuadTree) -> np.ndarray:
    """``tree.is_leaf``: no child in any quadrant (the four child ids all negative, i.e. the
    sign bit set in their bitwise and)."""
    c = tree.children
    return (c[:, 0] & c[:, 1] & c[:, 2] & c[:, 3]) < 0


def _leaf_components(tree: QuadTree, leaf_of: np.ndarray, pairs: np.ndarray,
                     isolated: np.ndarray, leaves: np.ndarray | None = None):
    """Number of components of the FMN before bridging, and a component label per vertex:
    components of the box graph numbered in order of their smallest box (the numbering of
    ``scipy.sparse.csgraph.connected_components``), by a union-find kernel."""
    if len(tree.vertices) == 0:
        return 0, np.zeros(0, np.int64)
    n_comp, box_label = _box_components(tree, pairs, leaf_of[isolated], leaves)
    return n_comp, box_label[leaf_of]


def _box_components(tree: QuadTree, pairs: np.ndarray, isolated_leaves: np.ndarray,
                    leaves: np.ndarray | None = None):
    """:func:`_leaf_components` on the boxes: the number of components holding vertices and a
    label per box, from the leaf pairs of rule 2 and the leaf pairs of the isolated edges."""
    from ..kernels import fmn as K

    if leaves is None:
        leaves = tree.leaves
    counts = tree.vertex_end[leaves] - tree.vertex_start[leaves]
    e = np.ascontiguousarray(pairs, dtype=np.int32).reshape(-1, 2)
    if len(isolated_leaves):
        e = np.concatenate([e, np.asarray(isolated_leaves, np.int32).reshape(-1, 2)])
    b = tree.n_boxes
    root = np.arange(b, dtype=np.int32)
    if len(e):
        K.union_roots(e, root)
    is_root = root == np.arange(b, dtype=np.int32)
    box_label = (np.cumsum(is_root) - 1)[root]
    held = np.bincount(box_label[leaves[counts > 0]], minlength=1) > 0
    return int(held.sum()), box_label

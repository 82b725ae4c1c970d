"""The graph object shared by every family (FMN, RGG, Delaunay, Gabriel and restrictions)."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from .validate import as_edge_indices, as_points


class Kind(enum.IntEnum):
    """The FMN rule that produced an edge, in priority order (an edge two rules produce keeps
    the smaller code). The codes are the int8 values stored in :attr:`Graph.kinds`."""

    CLIQUE = 0
    ADJACENT = 1
    ISOLATED = 2
    BRIDGE = 3

    @property
    def label(self) -> str:
        """Lower-case name, e.g. ``"clique"``."""
        return self.name.lower()

    @classmethod
    def header(cls, column: str = "kind") -> str:
        """A CSV column header spelling out the codes: ``kind(0=clique;1=adjacent;...)``."""
        return f"{column}(" + ";".join(f"{k.value}={k.label}" for k in cls) + ")"


#: Labels of :class:`Kind` by code (kept for callers that index by code).
KIND_NAMES = tuple(k.label for k in Kind)
#: Colours of the paper's Figure 2 (bridge is our addition).
KIND_COLORS = {"clique": "blue", "adjacent": "cyan", "isolated": "red", "bridge": "orange"}


def canonical_edges(edges, kinds=None):
    """Edges as an (E, 2) int64 array with i < j, unique, sorted lexicographically.

    Self-loops are dropped. Where an edge appears twice, the smallest kind code is kept.
    Returns ``(edges, kinds)`` (kinds None when not given). Non-integer indices (other than
    integral floats such as 3.0) raise ValueError.
    """
    e = as_edge_indices(edges)
    lo = np.minimum(e[:, 0], e[:, 1])
    hi = np.maximum(e[:, 0], e[:, 1])
    keep = lo != hi
    lo, hi = lo[keep], hi[keep]
    if kinds is not None:
        k = np.asarray(kinds).reshape(-1)
        if k.shape != (len(e),):
            raise ValueError(f"kinds must have one code per edge ({len(e)}); got {k.size}")
        k = k.astype(np.int8)[keep]
        order = np.lexsort((k, hi, lo))
    else:
        k = None
        order = np.lexsort((hi, lo))
    lo, hi = lo[order], hi[order]
    first = np.ones(lo.size, dtype=bool)
    first[1:] = (lo[1:] != lo[:-1]) | (hi[1:] != hi[:-1])
    out = np.stack([lo[first], hi[first]], axis=1)
    return out, (None if k is None else k[order][first])


def _check_canonical(points: np.ndarray, edges: np.ndarray, kinds: np.ndarray | None) -> None:
    """Raise ValueError unless ``edges`` is an (E, 2) int64 array of in-range pairs i < j in
    strictly increasing lexicographic order and ``kinds`` (if given) an (E,) int8 array."""
    if edges.dtype != np.int64 or edges.ndim != 2 or edges.shape[1] != 2:
        raise ValueError(
            f"edges must be an (E, 2) int64 array; got shape {edges.shape}, dtype {edges.dtype}"
        )
    n, m = len(points), len(edges)
    if kinds is not None and (kinds.dtype != np.int8 or kinds.shape != (m,)):
        raise ValueError(
            f"kinds must be an ({m},) int8 array; got shape {kinds.shape}, dtype {kinds.dtype}"
        )
    if m == 0:
        return
    if m >= _CHECK_BLOCK and _rows_canonical(edges, n) and (
            kinds is None or (int(kinds.min()) >= 0 and int(kinds.max()) < len(Kind))):
        return
    # the whole-array check: small inputs, and the error message of a failed block check
    i, j = edges[:, 0], edges[:, 1]
    ordered = bool((i < j).all())
    # with i < j in every row the smallest endpoint is a first one, the largest a second one
    lo, hi = (int(i.min()), int(j.max())) if ordered else (int(edges.min()), int(edges.max()))
    if lo < 0 or hi >= n:
        raise ValueError(f"edge endpoints must lie in [0, {n}); got range [{lo}, {hi}]")
    if kinds is not None and (kinds.min() < 0 or kinds.max() >= len(Kind)):
        raise ValueError(f"kinds must be Kind codes 0..{len(Kind) - 1}")
    if not ordered:
        bad = np.flatnonzero(i >= j)
        raise ValueError(
            f"edges must have i < j; row {bad[0]} is {edges[bad[0]].tolist()} "
            "(Graph.from_edges canonicalises)"
        )
    # 0 <= i < j < n: the key i n + j orders rows lexicographically (n < 2^31, no overflow)
    key = i * np.int64(n) + j
    if not bool((key[1:] > key[:-1]).all()):
        bad = np.flatnonzero(key[1:] <= key[:-1])
        raise ValueError(
            f"edges must be unique and sorted lexicographically; rows {bad[0]} and {bad[0] + 1} "
            f"are {edges[bad[0]].tolist()}, {edges[bad[0] + 1].tolist()} "
            "(Graph.from_edges canonicalises)"
        )


#: Rows per block of :func:`_rows_canonical`: the block's temporaries stay in cache.
_CHECK_BLOCK = 1 << 16


def _rows_canonical(edges: np.ndarray, n: int) -> bool:
    """Whether every row of the (E, 2) int64 ``edges`` lies in [0, n) with i < j and the rows
    strictly increase lexicographically: the whole-array rule of :func:`_check_canonical`,
    block by block (each block also holds the next block's first row, so every neighbouring
    pair is compared once), on a few threads for long lists (NumPy releases the GIL).
    False on any breach; the caller then finds and names it."""
    from .row_blocks import for_blocks

    m = len(edges)

    def block(rows: slice) -> bool:
        e = edges[rows.start:min(m, rows.stop + 1)]
        i, j = e[:, 0], e[:, 1]
        if not bool((i < j).all()) or int(i.min()) < 0 or int(j.max()) >= n:
            return False
        key = i * np.int64(n) + j  # in range, so no overflow (n < 2^31)
        return bool((key[1:] > key[:-1]).all())

    return all(for_blocks(block, m, _CHECK_BLOCK))


def _read_only(a: np.ndarray) -> np.ndarray:
    """A read-only view of ``a`` (the caller's array itself stays writeable)."""
    v = a.view()
    v.setflags(write=False)
    return v


@dataclass(frozen=True, eq=False)
class Graph:
    """An undirected geometric graph, immutable: the fields cannot be reassigned and the arrays
    are read-only views (``dataclasses.replace`` makes a changed copy, checked again).

    Attributes
    ----------
    points : (N, 2) float64 vertex positions.
    edges : (E, 2) int64, i < j, unique, sorted lexicographically (checked on construction;
        :meth:`from_edges` canonicalises any edge list).
    kinds : (E,) int8 :class:`Kind` codes for FMN edges, else None.
    name : family name, e.g. ``"FMN"``, ``"RGG(0.14)"``.
    meta : extra information (tree, parameters, counts).
    """

    points: np.ndarray
    edges: np.ndarray
    kinds: np.ndarray | None = None
    name: str = "graph"
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        points = _read_only(np.asarray(self.points))
        edges = _read_only(np.asarray(self.edges))
        kinds = None if self.kinds is None else _read_only(np.asarray(self.kinds))
        _check_canonical(points, edges, kinds)
        object.__setattr__(self, "points", points)
        object.__setattr__(self, "edges", edges)
        object.__setattr__(self, "kinds", kinds)

    @classmethod
    def from_edges(cls, points, edges, kinds=None, name="graph", meta=None):
        """A graph on ``points`` with any edge list: canonicalised by :func:`canonical_edges`
        (self-loops dropped, duplicates merged keeping the smallest kind code). Points must be
        finite (N, 2) coordinates and edges integer vertex indices (ValueError otherwise)."""
        pts = as_points(points, "points")
        e, k = canonical_edges(edges, kinds)
        return cls(pts, e, k, name, dict(meta or {}))

    def to_arrays(self, prefix: str) -> dict:
        """The saved-array form: ``{prefix_edges}`` plus ``{prefix_kinds}`` when kinds are set."""
        d = {f"{prefix}_edges": self.edges}
        if self.kinds is not None:
            d[f"{prefix}_kinds"] = self.kinds
        return d

    @classmethod
    def from_arrays(cls, data, prefix: str, points, name: str = "graph") -> Graph:
        """The graph saved by :meth:`to_arrays` in ``data`` (a dict or an ``np.load`` result)."""
        key = f"{prefix}_kinds"
        kinds = np.asarray(data[key]) if key in data else None
        return cls(np.asarray(points), np.asarray(data[f"{prefix}_edges"]), kinds, name)

    @property
    def n_nodes(self) -> int:
        return int(len(self.points))

    @property
    def n_edges(self) -> int:
        return int(len(self.edges))

    def lengths(self) -> np.ndarray:
        """Euclidean length of each edge."""
        if self.n_edges == 0:
            return np.zeros(0)
        d = self.points[self.edges[:, 0]] - self.points[self.edges[:, 1]]
        return np.hypot(d[:, 0], d[:, 1])

    def kind_names(self) -> list[str] | None:
        if self.kinds is None:
            return None
        labels = [k.label for k in Kind]
        return [labels[k] for k in self.kinds.tolist()]

    def kind_counts(self) -> dict[str, int]:
        if self.kinds is None:
            return {}
        counts = np.bincount(self.kinds, minlength=len(Kind))
        return {k.label: int(counts[k]) for k in Kind}

    def degrees(self) -> np.ndarray:
        return np.bincount(self.edges.ravel(), minlength=self.n_nodes)

    def csr(self, weighted: bool = False):
        """Symmetric adjacency as CSR arrays ``(indptr, indices, weights)`` (weights None unless
        ``weighted``: then Euclidean edge lengths)."""
        indptr, indices, edge = self.arc_csr()
        w = self.lengths()[edge] if weighted else None
        return indptr, indices, w

    def arc_csr(self):
        """``(indptr, indices, edge)``: the symmetric adjacency, each row sorted by column, and
        the edge of each arc (an index into :attr:`edges`). The edges are canonical, so feeding
        every reversed arc ``j -> i`` and then every arc ``i -> j`` in edge order to scipy's
        linear-time COO -> CSR conversion leaves each row sorted (columns below the row, then
        above it): no sort of the 2E arcs."""
        import scipy.sparse as sp

        n, m = self.n_nodes, self.n_edges
        if m == 0:
            return np.zeros(n + 1, dtype=np.int64), np.zeros(0, dtype=np.int64), \
                np.zeros(0, dtype=np.int64)
        i, j = self.edges[:, 0], self.edges[:, 1]
        a = sp.csr_matrix((np.arange(1, 2 * m + 1, dtype=np.float64),
                           (np.concatenate([j, i]), np.concatenate([i, j]))), shape=(n, n))
        a.sort_indices()  # (a check: the rows are sorted already)
        edge = a.data.astype(np.int64) - 1
        edge[edge >= m] -= m
        return a.indptr.astype(np.int64), a.indices.astype(np.int64), edge

    def to_scipy(self, weighted: bool = False):
        import scipy.sparse as sp

        n = self.n_nodes
        data = self.lengths() if weighted else np.ones(self.n_edges)
        m = sp.coo_matrix((data, (self.edges[:, 0], self.edges[:, 1])), shape=(n, n))
        return (m + m.T).tocsr()

    def to_networkx(self):
        """A networkx Graph with node attribute ``pos`` and edge attributes ``length``, ``kind``."""
        import networkx as nx

        g = nx.Graph()
        for i, p in enumerate(self.points):
            g.add_node(i, pos=(float(p[0]), float(p[1])))
        names = self.kind_names()
        for idx, ((i, j), length) in enumerate(zip(self.edges.tolist(), self.lengths().tolist())):
            attrs = {"length": length}
            if names is not None:
                attrs["kind"] = names[idx]
            g.add_edge(i, j, **attrs)
        return g

    def edge_set(self) -> set[tuple[int, int]]:
        return set(map(tuple, self.edges.tolist()))

    def __repr__(self) -> str:
        return f"Graph({self.name!r}, n_nodes={self.n_nodes}, n_edges={self.n_edges})"

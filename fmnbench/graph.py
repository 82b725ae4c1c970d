"""The graph object shared by every family (FMN, RGG, Delaunay, Gabriel and restrictions)."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from .csr import offsets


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
    Returns ``(edges, kinds)`` (kinds None when not given).
    """
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    lo = np.minimum(e[:, 0], e[:, 1])
    hi = np.maximum(e[:, 0], e[:, 1])
    keep = lo != hi
    lo, hi = lo[keep], hi[keep]
    if kinds is not None:
        k = np.asarray(kinds, dtype=np.int8).reshape(-1)[keep]
        order = np.lexsort((k, hi, lo))
    else:
        k = None
        order = np.lexsort((hi, lo))
    lo, hi = lo[order], hi[order]
    first = np.ones(lo.size, dtype=bool)
    first[1:] = (lo[1:] != lo[:-1]) | (hi[1:] != hi[:-1])
    out = np.stack([lo[first], hi[first]], axis=1)
    return out, (None if k is None else k[order][first])


@dataclass
class Graph:
    """An undirected geometric graph.

    Attributes
    ----------
    points : (N, 2) float64 vertex positions.
    edges : (E, 2) int64, i < j, unique, sorted lexicographically.
    kinds : (E,) int8 :class:`Kind` codes for FMN edges, else None.
    name : family name, e.g. ``"FMN"``, ``"RGG(0.14)"``.
    meta : extra information (tree, parameters, counts).
    """

    points: np.ndarray
    edges: np.ndarray
    kinds: np.ndarray | None = None
    name: str = "graph"
    meta: dict = field(default_factory=dict)

    @classmethod
    def from_edges(cls, points, edges, kinds=None, name="graph", meta=None):
        e, k = canonical_edges(edges, kinds)
        n = len(points)
        if e.size and (e.min() < 0 or e.max() >= n):
            raise ValueError(
                f"edge endpoints must lie in [0, {n}); got range [{e.min()}, {e.max()}]"
            )
        return cls(np.asarray(points, dtype=np.float64), e, k, name, dict(meta or {}))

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
        n = self.n_nodes
        src = np.concatenate([self.edges[:, 0], self.edges[:, 1]])
        dst = np.concatenate([self.edges[:, 1], self.edges[:, 0]])
        order = np.lexsort((dst, src))
        src, dst = src[order], dst[order]
        indptr = offsets(np.bincount(src, minlength=n))
        w = None
        if weighted:
            lw = self.lengths()
            w = np.concatenate([lw, lw])[order]
        return indptr, dst.astype(np.int64), w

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

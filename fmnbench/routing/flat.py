"""Flat shortest-path routing recomputed after every failure: the optimum that needs every
robot to hold a route to every other robot (N - 1 entries) and a global recompute.

After a set of failed links the whole table (all-pairs fewest-hop paths, scipy's BFS) is
recomputed on the surviving graph; ``recompute_seconds`` is that time. Ties between equal
paths are broken by scipy's search order (deterministic for a given graph).
"""

from __future__ import annotations

import time

import numpy as np

from ..core.graph import Graph

__all__ = ["FlatRouting", "flat_routing", "surviving", "shortest_lengths"]


def surviving(graph: Graph, failed=()) -> Graph:
    """``graph`` without the links ``failed`` (pairs, either order; ValueError for a non-link)."""
    if len(failed) == 0:
        return graph
    index = {(int(i), int(j)): k for k, (i, j) in enumerate(graph.edges.tolist())}
    down = np.zeros(graph.n_edges, bool)
    for pair in failed:
        i, j = (int(v) for v in pair)
        k = index.get((min(i, j), max(i, j)))
        if k is None:
            raise ValueError(f"({i}, {j}) is not a link of the graph")
        down[k] = True
    return Graph.from_edges(graph.points, graph.edges[~down], name=graph.name)


class FlatRouting:
    """All-pairs fewest-hop routes of ``graph`` without ``failed``: ``hops`` (N, N; inf where
    unreachable), ``recompute_seconds``."""

    def __init__(self, graph: Graph, failed=()):
        from scipy.sparse.csgraph import shortest_path

        self.graph = surviving(graph, failed)
        t0 = time.perf_counter()
        self.hops, self._pred = shortest_path(self.graph.to_scipy(), unweighted=True,
                                              directed=False, return_predecessors=True)
        self.recompute_seconds = time.perf_counter() - t0

    def route(self, s: int, t: int) -> list | None:
        """Robots on the route s → t, or None when t is cut off."""
        if not np.isfinite(self.hops[s, t]):
            return None
        path = [int(t)]
        while path[-1] != s:
            path.append(int(self._pred[s, path[-1]]))
        return path[::-1]

    def entries(self) -> np.ndarray:
        """(N,) routing entries per robot: one per other robot."""
        return np.full(self.graph.n_nodes, self.graph.n_nodes - 1, np.int64)


def flat_routing(graph: Graph, failed=()) -> FlatRouting:
    """Flat shortest-path routing of ``graph`` recomputed without the links ``failed``."""
    if not isinstance(graph, Graph):
        raise ValueError(f"graph must be a fmnbench Graph; got {type(graph).__name__}")
    return FlatRouting(graph, failed)


def shortest_lengths(graph: Graph, sources) -> np.ndarray:
    """(len(sources), N) Euclidean lengths of the shortest paths from ``sources`` (Dijkstra)."""
    from scipy.sparse.csgraph import dijkstra

    return dijkstra(graph.to_scipy(weighted=True), directed=False,
                    indices=np.asarray(sources, np.int64))

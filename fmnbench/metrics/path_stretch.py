"""Stretch of a graph against a reference graph on the same points (topology control's
spanner measure): over the pairs ``(s, t)`` connected in the reference, ``d_g(s, t) /
d_ref(s, t)``, with ``d`` a shortest-path distance under one of three link weights:

* ``"length"``: Euclidean link lengths (distance stretch);
* ``"power"``: ``length ** alpha`` (power stretch; a path's cost is its transmit energy);
* ``"hop"``: every link 1 (hop stretch).

Reference
---------
``reference`` is a :class:`Graph` on the same points, or a radius ``r`` (the unit-disk graph
``UDG(r) = fmnbench.rgg(points, r)``), or None: then the radius ``g.meta["r"]`` that restricted
and radio-range families record (``rgg``, ``restrict``); a graph without one (e.g. a Delaunay
graph) needs an explicit ``reference``, since its UDG radius would be a guess.

Pairs and sources
-----------------
``sources=None`` is exact (every unordered pair) up to :data:`EXACT_MAX` nodes and otherwise
draws :data:`DEFAULT_SOURCES` sources; an int draws that many distinct sources; an array gives
them. Draws use ``numpy.random.default_rng(seed)`` (``seed=None`` means 0, so the same call
gives the same answer). With sources, the pairs are ``(s, t)``, ``t != s``.

Pairs at reference distance 0 (coincident points joined by zero-length links) have stretch 1
when ``g`` also joins them at distance 0, and are infinite otherwise. Pairs that ``g``
disconnects have infinite stretch: ``max`` and ``mean`` are then ``inf`` and ``disconnected``
counts them, while ``max_connected`` and ``mean_connected`` cover the pairs ``g`` connects.
Shortest paths: ``scipy.sparse.csgraph.dijkstra`` in the working frame (lengths normalised by
a power of two, so the ratios are those of the caller's units and nothing overflows).
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from ..core.graph import Graph
from ..core.validate import check_choice, check_instance, frame_of
from .field_measures import _check_alpha

__all__ = ["stretch", "stretches", "EXACT_MAX", "DEFAULT_SOURCES"]

WEIGHTS = ("length", "power", "hop")
#: Largest graph whose stretch ``sources=None`` computes over every pair.
EXACT_MAX = 2000
#: Sources drawn by ``sources=None`` above :data:`EXACT_MAX` nodes.
DEFAULT_SOURCES = 32
#: Distance rows (float64 entries) held at once, both graphs together.
_ROW_ENTRIES = 2**24


def _reference(g: Graph, reference) -> Graph:
    from ..graphs.proximity import rgg

    if reference is None:
        r = g.meta.get("r")
        if r is None:
            raise ValueError(f"stretch of {g.name!r}: the graph records no radio range "
                             "(meta['r']); pass reference= (a Graph or a radius r for UDG(r))")
        return rgg(g.points, r)
    if isinstance(reference, numbers.Real) and not isinstance(reference, bool):
        return rgg(g.points, reference)
    ref = check_instance(reference, Graph, "reference", "fmnbench.Graph or a radius")
    if ref.points.shape != g.points.shape or not np.array_equal(ref.points, g.points):
        raise ValueError(f"reference {ref.name!r} must be a graph on the same points as "
                         f"{g.name!r} ({g.n_nodes} nodes)")
    return ref


def _sources(n: int, sources, seed):
    """``(sources, exact)``."""
    if sources is None:
        if n <= EXACT_MAX:
            return np.arange(n, dtype=np.int64), True
        sources = DEFAULT_SOURCES
    if isinstance(sources, numbers.Integral) and not isinstance(sources, bool):
        m = int(sources)
        if m < 1:
            raise ValueError(f"sources must be >= 1 when given as a count; got {m}")
        rng = np.random.default_rng(0 if seed is None else seed)
        return np.sort(rng.choice(n, size=min(m, n), replace=False)).astype(np.int64), False
    arr = np.asarray(sources)
    if arr.ndim != 1 or (arr.size and not np.issubdtype(arr.dtype, np.integer)):
        raise ValueError(f"sources must be a count or a 1-D array of node indices; got {arr!r:.60}")
    if arr.size and (arr.min() < 0 or arr.max() >= n):
        raise ValueError(f"sources must lie in [0, {n}); got range [{arr.min()}, {arr.max()}]")
    if len(np.unique(arr)) != len(arr):
        raise ValueError("sources must be distinct node indices")
    return arr.astype(np.int64), False


def _matrix(g: Graph, w: np.ndarray, weight: str, alpha: float, unit_exp: int):
    """Symmetric CSR matrix of ``g`` (explicit zeros kept: csgraph reads them as links)."""
    import scipy.sparse as sp

    indptr, indices, edge = g.arc_csr()
    if weight == "hop":
        data = np.ones(len(indices))
    else:
        # per edge, then to its two arcs (x - y = -(y - x) exactly, hypot ignores signs)
        d = w[g.edges[:, 0]] - w[g.edges[:, 1]]
        length = np.ldexp(np.hypot(d[:, 0], d[:, 1]), -unit_exp)
        data = (length if weight == "length" else length ** alpha)[edge]
    return sp.csr_matrix((data, indices, indptr), shape=(g.n_nodes, g.n_nodes))


def stretch(g: Graph, reference=None, weight: str = "length", alpha=2.0, sources=None,
            seed=None) -> dict:
    """Stretch of ``g`` against ``reference`` (module notes): a dict with ``max``, ``mean``,
    ``max_connected``, ``mean_connected``, ``pairs`` (pairs connected in the reference),
    ``disconnected``, ``sources``, ``exact``, ``weight``."""
    g = check_instance(g, Graph, "g", "fmnbench.Graph")
    return stretches([g], _reference(g, reference), weight, alpha, sources, seed)[0]


def stretches(graphs, reference: Graph, weight: str = "length", alpha=2.0, sources=None,
              seed=None) -> list[dict]:
    """:func:`stretch` of each of ``graphs`` (on the same points) against one ``reference``
    graph, the same numbers as one call each, with the reference's shortest paths searched
    once for all of them (the reference is usually the densest graph: UDG(r))."""
    from scipy.sparse.csgraph import dijkstra

    check_choice(weight, WEIGHTS, "weight")
    alpha = _check_alpha(alpha)
    graphs = [check_instance(g, Graph, "g", "fmnbench.Graph") for g in graphs]
    if not graphs:
        return []
    ref = _reference(graphs[0], reference)
    n = graphs[0].n_nodes
    src, exact = _sources(n, sources, seed)
    frame = frame_of(graphs[0].points, warn=False)
    w = frame.to_work(graphs[0].points)
    ref_longest = float(ref.lengths().max()) if ref.n_edges else 0.0
    unweighted = weight == "hop"
    chunk = max(1, _ROW_ENTRIES // max(1, 2 * n))
    tallies = []
    ref_mats = {}  # unit_exp -> the reference's matrix (scaled as a lone call would)
    for g in graphs:
        _reference(g, ref)  # same points
        longest = max(float(g.lengths().max()) if g.n_edges else 0.0, ref_longest)
        unit_exp = math.frexp(frame.length_to_work(longest))[1] if longest > 0 else 0
        if unit_exp not in ref_mats:
            ref_mats[unit_exp] = _matrix(ref, w, weight, alpha, unit_exp)
        tallies.append((_matrix(g, w, weight, alpha, unit_exp), unit_exp, [0, 0, 0.0, []]))
    for lo in range(0, len(src), chunk):
        s = src[lo:lo + chunk]
        d_refs = {}
        for a_g, unit_exp, t in tallies:
            if unit_exp not in d_refs:
                d_ref = dijkstra(ref_mats[unit_exp], indices=s, unweighted=unweighted)
                keep = np.isfinite(d_ref)
                keep[np.arange(len(s)), s] = False
                if exact:
                    keep &= np.arange(n)[None, :] > s[:, None]
                d_refs[unit_exp] = (d_ref, keep)
            d_ref, keep = d_refs[unit_exp]
            d_g = dijkstra(a_g, indices=s, unweighted=unweighted)
            _tally(t, d_ref[keep], d_g[keep])
    return [_result(t, weight, len(src), exact) for _, _, t in tallies]


def _tally(t: list, dr: np.ndarray, dg: np.ndarray) -> None:
    """Add one chunk's pairs to ``t = [pairs, broken, top, sums]``."""
    t[0] += int(dr.size)
    gone = ~np.isfinite(dg)
    t[1] += int(gone.sum()) + int(np.count_nonzero((dr == 0) & (dg > 0) & ~gone))
    ok = ~gone & ~((dr == 0) & (dg > 0))
    ratio = np.ones(int(ok.sum()))
    pos = dr[ok] > 0
    ratio[pos] = dg[ok][pos] / dr[ok][pos]
    if ratio.size:
        t[2] = max(t[2], float(ratio.max()))
        t[3].append(math.fsum(ratio))


def _result(t: list, weight: str, n_sources: int, exact: bool) -> dict:
    pairs, broken, top, sums = t
    connected = pairs - broken
    mean_c = math.fsum(sums) / connected if connected else 0.0
    worst = math.inf if broken else top
    return {"weight": weight, "max": worst, "mean": math.inf if broken else mean_c,
            "max_connected": top, "mean_connected": mean_c, "pairs": pairs,
            "disconnected": broken, "sources": n_sources, "exact": exact}

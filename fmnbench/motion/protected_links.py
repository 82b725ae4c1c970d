"""The tether's protected links from step to step: last step's forest kept, only its taut links
re-chosen (:mod:`fmnbench.motion.keep_connected`).

A full refresh (the minimum spanning forest of last step's links and every candidate link, each
step) costs a sort and an MST over some 3 N links, more than the plain step at 1e5 robots. Yet
the forest changes little per step, and only where it is thin. So :func:`refresh_forest` keeps
every protected link of length ``<= taut R`` as it is (*relaxed* links: far from R, they need no
repair) and re-chooses only the *taut* ones: the relaxed links are contracted (a union-find
kernel labels the trees they make), and a Kruskal MST over the contracted graph (few nodes)
picks among the taut links and the candidate links that join two different trees (of length
``<= entry``: hysteresis). A taut link stays unless a shorter candidate closes the same cut; two
trees that came within reach of each other get a link.

Connectivity: every taut link is in the Kruskal pool, so each cut it closed is closed again (by
it or by a shorter link), and the relaxed links stay: the new forest's components are those of
the old forest plus the candidates, never finer. With ``taut = 0`` every link is re-chosen and
the result is the exact MSF of the old links and the candidates (:func:`msf_links`).
"""

from __future__ import annotations

import numpy as np

from .connectivity import pair_lengths


def msf_links(n: int, candidates, lengths) -> np.ndarray:
    """Minimum spanning forest of the candidate links (weights: length ranks, so that no length
    is taken for scipy's implicit zero), (F, 2) int64 with i < j."""
    if len(candidates) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    out = np.asarray(candidates, dtype=np.int64)[_kruskal(n, candidates[:, 0],
                                                          candidates[:, 1], lengths)]
    out = np.sort(out, axis=1)
    return out[np.lexsort((out[:, 1], out[:, 0]))]


def _kruskal(n: int, a, b, lengths) -> np.ndarray:
    """Indices of the links ``(a, b)`` that Kruskal's algorithm keeps (ties: the earlier link),
    by scipy's MST on length ranks; parallel links between the same two nodes keep only the
    shortest (scipy would add them up)."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import minimum_spanning_tree

    order = np.argsort(lengths, kind="stable")
    lo = np.minimum(a, b)[order].astype(np.int64)
    hi = np.maximum(a, b)[order].astype(np.int64)
    ok = lo != hi
    order, lo, hi = order[ok], lo[ok], hi[ok]
    _, first = np.unique(lo * n + hi, return_index=True)
    first.sort()  # rank order
    order, lo, hi = order[first], lo[first], hi[first]
    if len(order) == 0:
        return order
    w = np.arange(1, len(order) + 1, dtype=np.float64)
    t = minimum_spanning_tree(sp.csr_matrix((w, (lo, hi)), shape=(n, n))).tocoo()
    return order[np.sort(t.data.astype(np.int64) - 1)]


def forest_roots(n: int, links) -> np.ndarray:
    """Each node's tree in the forest of ``links``: the smallest node of its component, by the
    FMN's union-find kernel (one thread, O(links))."""
    from ..kernels import fmn as K

    root = np.arange(n, dtype=np.int32)
    if len(links):
        K.union_roots(np.ascontiguousarray(links, dtype=np.int32).reshape(-1, 2), root)
    return root


def refresh_forest(x, links, candidates, r: float, entry: float,
                   taut: float) -> tuple[np.ndarray, np.ndarray]:
    """The protected links at positions ``x`` (module docstring): last step's ``links`` still
    ``<= r`` with the taut ones (``> taut r``) re-chosen among themselves and the ``candidates``
    of length ``<= entry`` that join two trees of the relaxed links. (F, 2) int64 and the
    links' lengths."""
    n = len(x)
    links = np.asarray(links, dtype=np.int64).reshape(-1, 2)
    d = pair_lengths(x, links)
    held = d <= r  # released past R (only a first-step link can be that long)
    if not held.all():
        links, d = links[held], d[held]
    loose = d > taut * r
    tight = np.flatnonzero(~loose)
    fixed = np.take(links, tight, axis=0)  # (row takes: see the candidates below)
    root = forest_roots(n, fixed)
    cand = np.asarray(candidates).reshape(-1, 2)
    # (np.take and a row take of the few hits: a boolean row mask over ~3N links is 4x slower)
    hit = np.flatnonzero(np.take(root, cand[:, 0]) != np.take(root, cand[:, 1]))
    cross = np.take(cand, hit, axis=0).astype(np.int64)
    dc = pair_lengths(x, cross)
    ok = dc <= entry
    pool = np.concatenate([np.take(links, np.flatnonzero(loose), axis=0), cross[ok]])
    dp = np.concatenate([d[loose], dc[ok]])
    if len(pool) == 0:
        return fixed, d[tight]
    pick = _kruskal(n, root[pool[:, 0]], root[pool[:, 1]], dp)
    return (np.concatenate([fixed, np.sort(pool[pick], axis=1)]),
            np.concatenate([d[tight], dp[pick]]))

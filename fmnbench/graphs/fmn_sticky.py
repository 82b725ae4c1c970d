"""Sticky adjacency of the following stable FMN (:mod:`fmnbench.graphs.fmn_follow`, rule 3):
the same edges as :func:`fmnbench.graphs.fmn_parts.keep_previous_adjacent` (its oracle in
the tests), faster on the following rule's sorted pairs.

Why: of the previous ``adjacent`` edges whose cliques are still an adjacent pair, most are far
longer than ``(1 + h)`` times the pair's closest pair; one kernel finds each edge's pair and
drops those by squared lengths with a margin, so the exact lengths (``np.hypot``, as the
oracle) are taken only for the few that may stay, and not even for a pair's only candidate
when its squares put it surely within ``(1 + h)``."""

from __future__ import annotations

import numpy as np

from ..core import csr, runtime
from .fmn_parts import _lengths, _put_shortest, _rows_where

#: Relative margin on the squared-length cut: far above the few ulps by which squares and
#: ``np.hypot`` may round apart, so no edge the exact test keeps is cut.
SQUARE_MARGIN = 1e-9


def keep_sticky_adjacent(adjacent, pairs, n_groups, work, h, old_groups) -> None:
    """In place, as :func:`fmnbench.graphs.fmn_parts.keep_previous_adjacent` with its
    ``old_groups`` (:func:`fmnbench.graphs.fmn_parts.previous_adjacent`'s answer): the
    closest pair ``adjacent[i]`` of the cliques ``pairs[i]`` (rows a < b, sorted by
    ``(a, b)``) is replaced by the shortest previous ``adjacent`` edge joining the same two
    cliques whose length is within ``(1 + h)`` of it (ties: the lowest edge)."""
    from ..kernels import clique_pairs as KC

    old, a, b = old_groups
    if not len(old) or not len(pairs):
        return
    runtime.ensure_init()
    ptr = csr.offsets(np.bincount(pairs[:, 0], minlength=n_groups)[:n_groups])
    slot = np.empty(len(old), np.int64)
    sure = np.empty(len(old), np.int8)
    KC.sticky_candidates(ptr, np.ascontiguousarray(pairs[:, 1], np.int64),
                         np.ascontiguousarray(a, np.int64), np.ascontiguousarray(b, np.int64),
                         np.ascontiguousarray(old, np.int64),
                         np.ascontiguousarray(adjacent, np.int64),
                         np.ascontiguousarray(work, np.float64),
                         float((1 + h) ** 2 * (1 + SQUARE_MARGIN)),
                         float((1 + h) ** 2 * (1 - SQUARE_MARGIN)), slot, sure)
    hit = np.flatnonzero(slot >= 0)
    slot, sure = slot[hit], sure[hit]
    # a pair's only candidate, surely within (1 + h): the oracle's answer without its length
    alone = np.bincount(slot, minlength=len(pairs))[slot] == 1
    direct = alone & (sure == 1)
    adjacent[slot[direct]] = _rows_where(old, hit[direct])
    rest, slot = hit[~direct], slot[~direct]
    old = _rows_where(old, rest)
    length = _lengths(work, old)
    keep = length <= (1 + h) * _lengths(work, _rows_where(adjacent, slot))
    _put_shortest(adjacent, _rows_where(old, keep), slot[keep], length[keep])

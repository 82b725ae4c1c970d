"""The stable quad-tree of moving points (:func:`stable_quadtree`): FMMLIB2D's tree with a
tracked root and split hysteresis, rebuilt incrementally on the previous step's grid where it
can be (:func:`fmnbench.tree.incremental.rebuild`)."""

from __future__ import annotations

import numbers
import time

import numpy as np

from ..core import runtime
from ..core.validate import INT32_MAX, frame_and_box
from . import incremental as incremental_tree
from .build import (
    MAX_LEVEL,
    QuadTree,
    _build,
    _fitted_root,
    _tree_inputs,
    box_keys,
    remap_boxes,
)

#: A tracked root (:func:`stable_quadtree`) is fitted afresh once its side exceeds this many
#: times the larger extent of the points, or when doubling it this many times does not cover
#: them.
ROOT_SLACK_MAX = 4.0
ROOT_DOUBLINGS_MAX = 2

#: The largest split hysteresis: a leaf may then hold up to ``leaf_size + 64`` vertices, whose
#: clique is already ~30 times the edges of a leaf of 10; beyond that the "hysteresis" is a
#: different (much coarser) tree, not a damping of the splits.
SPLIT_HYSTERESIS_MAX = 64


def check_split_hysteresis(k) -> int:
    """The split hysteresis of :func:`stable_quadtree`: an integer in
    ``[0, SPLIT_HYSTERESIS_MAX]``."""
    what = f"split_hysteresis must be an integer from 0 to {SPLIT_HYSTERESIS_MAX}"
    if isinstance(k, bool) or not isinstance(k, numbers.Integral):
        if isinstance(k, float) and k.is_integer():
            k = int(k)
        else:
            raise ValueError(f"{what}; got {k!r}")
    if not 0 <= k <= SPLIT_HYSTERESIS_MAX:
        raise ValueError(f"{what}; got {k}")
    return int(k)


def stable_quadtree(points, previous: QuadTree | None = None, split_hysteresis: int = 0,
                    leaf_size=None, eps: float = 0.5e-3, extra_points=None, *,
                    incremental: bool = True) -> QuadTree:
    """The quad-tree of moving ``points`` given the tree ``previous`` of the same points (row
    i the same robot) one step earlier: :func:`quadtree` with two departures from FMMLIB2D's
    rules, both meant to keep the boxes still while the points jitter.

    * *tracked root*: the previous root square moves by the mean displacement of the vertices
      and keeps its side while it holds all points (vertices and extra points); when points
      leave it, it doubles around itself: along each axis the old root lies centred in the
      new one, or, where points left it on one side by more than half its side, at the end
      away from them; every box below the old root stays a box of the new grid (see
      :attr:`QuadTree.previous_root`), at most :data:`ROOT_DOUBLINGS_MAX` times. It is
      fitted afresh (FMMLIB2D's root) when that fails, when its side exceeds
      :data:`ROOT_SLACK_MAX` times the points' larger extent, or without ``previous``;
    * *split hysteresis* ``k = split_hysteresis`` (only with a tracked root): a box that was a
      leaf of ``previous`` splits only while it holds more than ``leaf_size + k`` vertices
      (or extra points), a box that was split stays split while it holds more than
      ``max(leaf_size - k, 1)``; other boxes split above ``leaf_size`` as usual.

    With ``previous=None``, or ``k = 0`` and a root that did not move, the tree is
    :func:`quadtree`'s.

    When the tracked root keeps the previous side (``previous_root == (0, 0, 0)``) and
    ``incremental`` (default), the tree is rebuilt from ``previous``: boxes whose split
    decision did not change are kept and only the rest is split and walked afresh
    (:func:`fmnbench.tree.incremental.rebuild`); the result is the full build's, array for
    array (``incremental=False`` forces the full build).
    """
    vertices, extra, leaf_size = _tree_inputs(points, extra_points, leaf_size, eps)
    k = check_split_hysteresis(split_hysteresis)
    if previous is not None:
        if not isinstance(previous, QuadTree):
            raise ValueError(f"previous must be a fmnbench.QuadTree (or None); got "
                             f"{type(previous).__name__}")
        if previous.vertices.shape != vertices.shape:
            raise ValueError(f"previous has {len(previous.vertices)} vertices; points have "
                             f"{len(vertices)}")
    runtime.ensure_init()
    t0 = time.perf_counter()
    frame, lo, hi = frame_and_box(vertices, extra)
    wv, we = frame.to_work(vertices), frame.to_work(extra)
    root, root_box = None, None
    if previous is not None and lo is not None:
        root, root_box = _tracked_root(previous, vertices, frame, lo, hi)
    if root is None:
        root = _fitted_root(frame, lo, hi)
    if incremental and root_box == (0, 0, 0):
        # the previous grid: rebuild only what changed
        return incremental_tree.rebuild(previous, vertices, extra, leaf_size, frame, wv, we, root,
                                        k, root_box, t0)
    thresholds = None
    if root_box is not None and k > 0:
        thresholds = _split_thresholds(previous, root_box, leaf_size, k)
    return _build(vertices, extra, leaf_size, frame, wv, we, root, thresholds, root_box, t0)


def _tracked_root(previous: QuadTree, vertices, frame, lo, hi):
    """The tracked root ``(lo, pad, side, center)`` in the working frame and the previous
    root's box in it, or ``(None, None)`` where the root must be fitted afresh."""
    anchor = previous.root_anchor
    if anchor is None:
        corner = previous.root_center - previous.root_side / 2
        anchor = np.concatenate([corner, np.zeros(2)])
    with np.errstate(all="ignore"):
        d = (vertices - previous.vertices).mean(axis=0) if len(vertices) else np.zeros(2)
    if not np.isfinite(d).all():
        return None, None
    lo_w = frame.to_work((anchor[:2] + d)[None])[0]
    pad_w = np.ldexp(np.asarray(anchor[2:], np.float64), frame.exponent)
    side_w = float(np.ldexp(float(previous.root_side), frame.exponent))
    blo, bhi = frame.to_work(lo[None])[0], frame.to_work(hi[None])[0]
    ext = float((bhi - blo).max())
    if not (np.isfinite(side_w) and side_w > 0 and ext > 0):
        return None, None
    s, nx, ny = 0, 0, 0
    for doubling in range(ROOT_DOUBLINGS_MAX + 1):
        under = -((blo - lo_w) + pad_w)  # > 0: how far points lie below the root
        over = (bhi - lo_w) + pad_w - side_w  # > 0: how far above
        below = under > 0  # the kernels' cell formula, at the box corners
        above = ((bhi - lo_w) + pad_w) / side_w > 1
        if not (below | above).any():
            break
        if doubling == ROOT_DOUBLINGS_MAX:
            return None, None
        # where the old root goes in the new one, in quarters of the new side: centred (1),
        # at the top (2: points left far below) or at the bottom (0: far above)
        quarter = np.where((under > side_w / 2) & (over <= side_w / 2), 2,
                           np.where((over > side_w / 2) & (under <= side_w / 2), 0, 1))
        pad_w = pad_w + quarter * (side_w / 2)
        nx, ny = nx + (int(quarter[0]) << s), ny + (int(quarter[1]) << s)
        side_w *= 2
        s += 1
    if side_w > ROOT_SLACK_MAX * ext:
        return None, None
    center = (lo_w - pad_w) + side_w / 2
    return (lo_w, pad_w, side_w, center), (s, nx, ny)


def _split_thresholds(previous: QuadTree, root_box, leaf_size: int, k: int):
    """``thresholds(level, ix, iy)`` of :func:`_build` for split hysteresis ``k``."""
    lev, bx, by, fits = remap_boxes(previous.level, previous.ix, previous.iy, root_box)
    fits &= lev <= MAX_LEVEL  # boxes pushed below the depth cap have no threshold
    keys = box_keys(lev[fits], bx[fits], by[fits])
    o = np.argsort(keys)
    keys = np.append(keys[o], np.iinfo(np.int64).max)  # a sentinel no box key reaches
    limit = np.where(previous.is_leaf[fits][o], min(leaf_size + k, INT32_MAX),
                     max(leaf_size - k, 1)).astype(np.int32)
    limit = np.append(limit, leaf_size)

    def thresholds(level, ix, iy):
        q = ((1 << 2 * level) - 1) // 3 + ix * (1 << level) + iy  # box_keys at one level
        at = np.searchsorted(keys, q)
        return np.where(keys[at] == q, limit[at], leaf_size)

    return thresholds

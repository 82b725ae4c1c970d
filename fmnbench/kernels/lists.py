"""Taichi kernels for the interaction lists of the adaptive (non-level-restricted) quad-tree.

All lists are CSR arrays over boxes, built in two passes (``fill == 0`` counts, ``fill == 1``
writes at ``out[ptr[b]:]``), with a deterministic order (pre-order walks, children by
quadrant). ``nsrc[b]`` is the number of sources in box b; boxes without sources never enter
a list, and only boxes with targets get lists.

* list 2 of b: same-level children of the colleagues of parent(b) not touching b (M2L);
* list 3 of a leaf b: boxes c with level(c) > level(b), c not touching b, parent(c) touching b
  (M2P, or P2P when c holds few sources);
* list 4 of b: leaves c with level(c) < level(b), c touching parent(b) but not b (P2L, or P2P);
* list 1 of a leaf b: the tree's adjacent leaves plus b itself (P2P).
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.

import taichi as ti

from .tree import _touch
from .types import i32_1d, i32_2d, i64_1d


@ti.kernel
def lists_24(
    boxes: i32_1d,
    level: i32_1d,
    ix: i64_1d,
    iy: i64_1d,
    parent: i32_1d,
    children: i32_2d,
    skip: i32_1d,
    is_leaf: i32_1d,
    nsrc: i32_1d,
    fill: ti.i32,
    ptr2: i64_1d,
    ptr4: i64_1d,
    cnt2: i32_1d,
    cnt4: i32_1d,
    out2: i32_1d,
    out4: i32_1d,
):
    """Lists 2 and 4 of each box in ``boxes`` by one walk over the boxes touching parent(b)
    at levels <= level(parent(b)). Rows are indexed by position t in ``boxes``."""
    nboxes = level.shape[0]
    for t in range(boxes.shape[0]):
        b = boxes[t]
        p = parent[b]
        n2 = 0
        n4 = 0
        if p >= 0:
            lp = level[p]
            i = 0
            while i < nboxes:
                if _touch(level, ix, iy, i, p):
                    if is_leaf[i]:
                        # a leaf no finer than parent(b), touching parent(b): list 4 if apart
                        if nsrc[i] > 0 and _touch(level, ix, iy, i, b) == 0:
                            if fill:
                                out4[ptr4[t] + n4] = i
                            n4 += 1
                        i = skip[i]
                    elif level[i] == lp:
                        # a colleague of parent(b): its children apart from b are list 2
                        for q in ti.static(range(4)):
                            c = children[i, q]
                            if c >= 0:
                                if nsrc[c] > 0 and _touch(level, ix, iy, c, b) == 0:
                                    if fill:
                                        out2[ptr2[t] + n2] = c
                                    n2 += 1
                        i = skip[i]
                    else:
                        i += 1
                else:
                    i = skip[i]
        cnt2[t] = n2
        cnt4[t] = n4


@ti.kernel
def list_3(
    leaves: i32_1d,
    level: i32_1d,
    ix: i64_1d,
    iy: i64_1d,
    children: i32_2d,
    skip: i32_1d,
    is_leaf: i32_1d,
    nsrc: i32_1d,
    fill: ti.i32,
    ptr: i64_1d,
    cnt: i32_1d,
    out: i32_1d,
):
    """List 3 of each leaf in ``leaves``: children apart from b of non-leaf boxes that touch b
    and are no coarser than b. Rows are indexed by position t in ``leaves``."""
    nboxes = level.shape[0]
    for t in range(leaves.shape[0]):
        b = leaves[t]
        n = 0
        i = 0
        while i < nboxes:
            if _touch(level, ix, iy, i, b):
                if is_leaf[i]:
                    i = skip[i]
                else:
                    if level[i] >= level[b]:
                        for q in ti.static(range(4)):
                            c = children[i, q]
                            if c >= 0:
                                if nsrc[c] > 0 and _touch(level, ix, iy, c, b) == 0:
                                    if fill:
                                        out[ptr[t] + n] = c
                                    n += 1
                    i += 1
            else:
                i = skip[i]
        cnt[t] = n

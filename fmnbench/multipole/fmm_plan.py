"""The plan of one FMM: box arrays, source and target ranges, points in Morton order and the
interaction lists of a quad-tree (:class:`_Plan`, built by :func:`fmnbench.multipole.driver.fmm`
and :func:`fmnbench.multipole.driver.plan`), in the tree's working frame.
"""

from __future__ import annotations

import numpy as np

from ..core import csr
from ..tree.build import QuadTree, sorted_work_vertices

#: The top levels of the tree, while they hold at most this many boxes in all, get their
#: colleague rows in one serial launch rather than one parallel launch per level.
SERIAL_BOXES = 6000


def _pairs(a: np.ndarray) -> np.ndarray:
    """A C-contiguous (n, 2) float64 array viewed as n complex numbers (one 16-byte item per
    row: numpy permutes those several times faster than rows of a 2-D array)."""
    return np.ascontiguousarray(a, np.float64).view(np.complex128).reshape(-1)


def _permute_rows(a: np.ndarray, order: np.ndarray) -> np.ndarray:
    """``a[order]`` for an (n, 2) float64 array."""
    return _pairs(a).take(order).view(np.float64).reshape(-1, 2)


class _Plan:
    """Box arrays, source/target ranges, sorted points and interaction lists of one tree (in
    its working frame; ``sources`` only give the count, the tree holds their coordinates)."""

    def __init__(self, tree: QuadTree, targets_given: bool, sources, charges, p: int):
        from ..kernels import lists as KL

        self.tree = tree
        B = tree.n_boxes
        self.B, self.p = B, p
        self.level = np.ascontiguousarray(tree.level, np.int32)
        self.ix = np.ascontiguousarray(tree.ix, np.int64)
        self.iy = np.ascontiguousarray(tree.iy, np.int64)
        self.parent = np.ascontiguousarray(tree.parent, np.int32)
        self.children = np.ascontiguousarray(tree.children, np.int32)
        self.skip = np.ascontiguousarray(tree.skip, np.int32)
        c = tree.children  # a leaf has no child: the sign bit set in all four ids
        self.is_leaf = ((c[:, 0] & c[:, 1] & c[:, 2] & c[:, 3]) < 0).astype(np.int32)
        self.center = np.ascontiguousarray(tree.work_center)
        self.side = np.ascontiguousarray(tree.work_side)
        self.tstart = np.ascontiguousarray(tree.vertex_start, np.int32)
        self.tend = np.ascontiguousarray(tree.vertex_end, np.int32)
        self.torder = tree.vertex_order
        if targets_given:
            self.sstart = np.ascontiguousarray(tree.extra_start, np.int32)
            self.send = np.ascontiguousarray(tree.extra_end, np.int32)
            self.sorder = tree.extra_order
        else:
            self.sstart, self.send, self.sorder = self.tstart, self.tend, self.torder
        self.nsrc = (self.send - self.sstart).astype(np.int32)
        self.ntrg = (self.tend - self.tstart).astype(np.int32)
        # (the vertices in Morton order: the one array the tree's FMN reads too)
        self.tpts = sorted_work_vertices(tree)
        self.spts = _permute_rows(tree.work_extra, self.sorder) if targets_given else self.tpts
        self.sq = charges.take(self.sorder)
        self.src_leaves = np.flatnonzero((self.is_leaf == 1) & (self.nsrc > 0)).astype(np.int32)
        self.trg_leaves = np.flatnonzero((self.is_leaf == 1) & (self.ntrg > 0)).astype(np.int32)
        self.trg_boxes = np.flatnonzero((self.ntrg > 0) & (self.parent >= 0)).astype(np.int32)
        # (int8 levels: numpy's stable sort is then a radix sort; levels are <= 30)
        by_level = np.argsort(self.level.astype(np.int8), kind="stable").astype(np.int32)
        self.by_level = by_level
        depth = int(self.level.max()) if B else 0
        self.level_bounds = np.searchsorted(self.level[by_level], np.arange(depth + 2))
        self.depth = depth

        # Colleagues (same-level touching boxes), the coarser leaves touching each box and
        # the sizes of lists 2 and 4, level by level from the root.
        nb = max(B, 1)
        # (-1: no box; a memset costs less than the kernel's writes, box by box)
        self.col = np.full((nb, 9), -1, np.int32)
        coarse = np.full((nb, KL.COARSE_MAX), -1, np.int32)
        cnt2 = np.zeros(nb, np.int32)
        cnt4 = np.zeros(nb, np.int32)
        overflow = np.zeros(1, np.int32)
        busy = np.zeros(nb, np.int32)  # whether a box's rows hold any box
        args = (self.level, self.ix, self.iy, self.parent, self.children, self.is_leaf,
                self.nsrc, self.col, coarse, cnt2, cnt4, overflow, busy)
        lb = self.level_bounds
        top = 0  # the levels above `top` go in one serial launch (a launch costs more)
        while top <= depth and lb[top + 1] <= SERIAL_BOXES:
            top += 1
        if top:
            KL.colleagues_level(by_level, 0, int(lb[top]), 1, *args)
        for lev in range(top, depth + 1):
            if lb[lev + 1] > lb[lev]:
                KL.colleagues_level(by_level, int(lb[lev]), int(lb[lev + 1]), 0, *args)
        if overflow[0]:
            raise RuntimeError("a box touches more coarser leaves than COARSE_MAX (internal "
                               "error)")

        # Lists 2 and 4 (rows: positions in trg_boxes), filled only for non-empty rows.
        tb = self.trg_boxes
        c2, c4 = cnt2[tb], cnt4[tb]
        self.ptr2, self.ptr4 = csr.offsets(c2), csr.offsets(c4)
        self.idx2 = np.zeros(max(int(self.ptr2[-1]), 1), np.int32)
        self.idx4 = np.zeros(max(int(self.ptr4[-1]), 1), np.int32)
        rows = np.flatnonzero((c2 > 0) | (c4 > 0)).astype(np.int32)
        if len(rows):
            KL.fill_24(rows, tb, self.level, self.ix, self.iy, self.parent, self.children,
                       self.is_leaf, self.nsrc, self.col, coarse, self.ptr2, self.ptr4,
                       self.idx2, self.idx4)

        # List 3 (rows: positions in trg_leaves): count every row, fill the non-empty ones.
        tl = self.trg_leaves
        args3 = (tl, self.level, self.ix, self.iy, self.children, self.skip, self.col,
                 self.is_leaf, self.nsrc)
        c3 = np.zeros(max(len(tl), 1), np.int32)
        # (list 3 comes from the colleague row: a leaf whose rows are empty has none)
        rows = np.flatnonzero(busy[tl]).astype(np.int32)
        if len(rows):
            KL.list_3_rows(rows, *args3, 0, np.zeros(1, np.int64), c3, np.zeros(1, np.int32))
        self.ptr3 = csr.offsets(c3[:len(tl)])
        self.idx3 = np.zeros(max(int(self.ptr3[-1]), 1), np.int32)
        rows = np.flatnonzero(c3[:len(tl)]).astype(np.int32)
        if len(rows):
            KL.list_3_rows(rows, *args3, 1, self.ptr3, c3, self.idx3)
        self.adj_ptr = np.ascontiguousarray(tree.adjacent_ptr, np.int64)
        self.adj_idx = (np.ascontiguousarray(tree.adjacent_idx, np.int32)
                        if len(tree.adjacent_idx) else np.zeros(1, np.int32))
        self.ptr_direct, self.idx_direct = self._direct_lists()

    def _direct_lists(self):
        """Every direct (P2P) interaction of each target leaf, one CSR over the rows of
        ``trg_leaves``: the leaf itself and its adjacent leaves (list 1), the boxes of its
        list 3 with at most p sources, and its list 4 when it holds at most p targets; only
        boxes holding sources (the others add nothing). One kernel sums them all (M2P and
        P2L skip these boxes): the P2P code is compiled once, not in three kernels (each copy
        cost a fresh process ~0.1 s of Taichi's front end and LLVM's compile)."""
        tl, p = self.trg_leaves, self.p
        nl = len(tl)
        if nl == 0:
            return np.zeros(1, np.int64), np.zeros(1, np.int32)
        has_src = self.nsrc > 0
        own = has_src[tl]
        itself = (csr.offsets(own), tl[own])
        row_of = np.full(self.B, -1, np.int64)
        row_of[tl] = np.arange(nl)
        adjacent = self._adjacent_sources(row_of, has_src)
        n3 = int(self.ptr3[-1])
        row3 = np.repeat(np.arange(nl), np.diff(self.ptr3))
        small = self.nsrc[self.idx3[:n3]] <= p
        list3 = (csr.offsets(np.bincount(row3[small], minlength=nl)), self.idx3[:n3][small])
        # list 4 of the leaves with at most p targets (trg_leaves is a subsequence of
        # trg_boxes, both in box order, so the rows come in leaf order), where it has boxes
        tb = self.trg_boxes
        direct = (self.is_leaf[tb] == 1) & (self.ntrg[tb] <= p) & (np.diff(self.ptr4) > 0)
        rows4 = np.flatnonzero(direct)
        _, idx4 = csr.take_rows(self.ptr4, self.idx4, rows4)
        counts4 = np.zeros(nl, np.int64)
        counts4[row_of[tb[rows4]]] = np.diff(self.ptr4)[rows4]
        ptr, idx = csr.concat_rows([itself, adjacent, list3, (csr.offsets(counts4), idx4)])
        return ptr, (np.ascontiguousarray(idx, np.int32) if len(idx) else np.zeros(1, np.int32))

    def _adjacent_sources(self, row_of, has_src):
        """List 1 without the leaf itself: per row of ``trg_leaves``, its adjacent leaves
        that hold sources, in box order (as in the tree's adjacency rows). Few source leaves
        (a swarm in a field of a few charges): from their own rows, the adjacency being
        symmetric; else the target leaves' rows, filtered."""
        tl = self.trg_leaves
        nl = len(tl)
        sl = self.src_leaves
        if 4 * len(sl) < nl:
            ptr, t = csr.take_rows(self.adj_ptr, self.adj_idx, sl)
            c = np.repeat(sl.astype(np.int64), np.diff(ptr))
            rows = row_of[t]
            keep = rows >= 0  # adjacent leaves that hold targets
            rows, c = rows[keep], c[keep]
            order = np.argsort(rows * self.B + c, kind="stable")
            return csr.offsets(np.bincount(rows, minlength=nl)), c[order].astype(np.int32)
        ptr, idx = csr.take_rows(self.adj_ptr, self.adj_idx, tl)
        keep = has_src[idx]
        if keep.all():
            return ptr, idx
        rows = np.repeat(np.arange(nl), np.diff(ptr))
        return csr.offsets(np.bincount(rows[keep], minlength=nl)), idx[keep]

    @staticmethod
    def busy_rows(items, ptr):
        """``(items', ptr')``: the items whose CSR rows are not empty and their rows' pointer
        (the entries stay where they are: empty rows hold none). A kernel over them does
        what it does over all items, minus the items with nothing to add."""
        counts = np.diff(ptr)
        busy = counts > 0
        if busy.all():
            return items, ptr
        return np.ascontiguousarray(items[busy]), csr.offsets(counts[busy])

    def list_sizes(self) -> dict:
        return {"list1": int(self.adj_ptr[-1]) + len(self.trg_leaves),
                "list2": int(self.ptr2[-1]), "list3": int(self.ptr3[-1]),
                "list4": int(self.ptr4[-1])}

"""Taichi kernels of the following stable FMN's cliques (:mod:`fmnbench.graphs.fmn_follow`,
rules 1 and 2), the passes over all vertices: the members and summed displacements of each
previous clique, the members that stay in their moved box, their new clique numbers, and the
fresh cliques of the free vertices by leaf.

The sums run on one thread in increasing vertex order, as ``np.bincount`` adds its weights,
so they are NumPy's bit for bit; the rest compares and counts (integer atomics), and the
divisions and products per clique stay in NumPy.
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.
import taichi as ti

from .types import f64_1d, f64_2d, i32_1d, i64_1d


@ti.kernel
def clique_sums(clique_of: i64_1d, x: f64_2d, prev_x: f64_2d, count: i64_1d, sums: f64_2d):
    """Per clique c (``clique_of``; -1: none): ``count[c]`` its members and ``sums[c]`` the
    sum of their displacements ``x - prev_x``, added in increasing vertex order (``count``
    and ``sums`` zeroed by the caller). One thread."""
    ti.loop_config(serialize=True)
    for i in range(clique_of.shape[0]):
        c = clique_of[i]
        if c >= 0:
            count[c] += 1
            sums[c, 0] += x[i, 0] - prev_x[i, 0]
            sums[c, 1] += x[i, 1] - prev_x[i, 1]


@ti.kernel
def members_inside(clique_of: i64_1d, x: f64_2d, centre: f64_2d, half: f64_1d,
                   inside: i32_1d, kept: i64_1d):
    """``inside[i]`` = 1 when vertex i lies in its clique's closed square (``centre``,
    half side ``half``), else 0; ``kept[c]`` counts them per clique (zeroed by the caller)."""
    for i in range(clique_of.shape[0]):
        c = clique_of[i]
        r = 0
        if c >= 0:
            if (ti.abs(x[i, 0] - centre[c, 0]) <= half[c]
                    and ti.abs(x[i, 1] - centre[c, 1]) <= half[c]):
                r = 1
                ti.atomic_add(kept[c], 1)
        inside[i] = r


@ti.kernel
def carried_numbers(clique_of: i64_1d, inside: i32_1d, number: i64_1d, out: i64_1d):
    """``out[i]``: the new number ``number[c]`` of vertex i's clique c when it stays
    (``inside[i]``), else ``number[c]`` is -1 for a clique that is not carried, and -1 for a
    vertex that leaves or had none."""
    for i in range(clique_of.shape[0]):
        c = clique_of[i]
        v = ti.i64(-1)
        if c >= 0 and inside[i] == 1:
            v = number[c]
        out[i] = v


@ti.kernel
def leaves_with_free(leaves: i32_1d, vstart: i32_1d, vend: i32_1d, order: i64_1d,
                     group: i64_1d, present: i32_1d):
    """``present[k]`` = 1 when leaf ``leaves[k]`` (its vertices ``order[vstart:vend]``)
    holds a vertex i with ``group[i] < 0`` (free), else 0."""
    for k in range(leaves.shape[0]):
        b = leaves[k]
        f = 0
        for p in range(vstart[b], vend[b]):
            if group[order[p]] < 0:
                f = 1
        present[k] = f


@ti.kernel
def assign_free(leaves: i32_1d, vstart: i32_1d, vend: i32_1d, order: i64_1d,
                number: i64_1d, group: i64_1d):
    """Each free vertex (``group < 0``) of leaf ``leaves[k]`` joins clique ``number[k]``."""
    for k in range(leaves.shape[0]):
        b = leaves[k]
        for p in range(vstart[b], vend[b]):
            i = order[p]
            if group[i] < 0:
                group[i] = number[k]


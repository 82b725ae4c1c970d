"""Exact O(N·M) Taichi oracle for the 2-D Laplace sums of :mod:`fmnbench.multipole`.

pot_i = sum_j q_j log|x_i - y_j|, grad_i its gradient in x_i; pairs at distance 0 are skipped.
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.

import taichi as ti

from .types import f64_1d, f64_2d


@ti.kernel
def direct_sum(spts: f64_2d, sq: f64_1d, tpts: f64_2d, pot: f64_1d, grad: f64_2d):
    for i in range(tpts.shape[0]):
        px = tpts[i, 0]
        py = tpts[i, 1]
        ph = 0.0
        gx = 0.0
        gy = 0.0
        for j in range(spts.shape[0]):
            dx = px - spts[j, 0]
            dy = py - spts[j, 1]
            r2 = dx * dx + dy * dy
            if r2 > 0.0:
                q = sq[j]
                ph += 0.5 * q * ti.log(r2)
                gx += q * dx / r2
                gy += q * dy / r2
        pot[i] = ph
        grad[i, 0] = gx
        grad[i, 1] = gy

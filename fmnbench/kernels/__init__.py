"""Layer 1, Taichi kernels: ``@ti.kernel``/``@ti.func`` over ndarrays fed from NumPy (f64,
outermost loop parallel, no globals), driven by the layers above.

May import: ``core`` (and ``taichi``).
"""

from ..core.frontend import install as _install_frontend_memos

_install_frontend_memos()  # before the kernel modules' decorators run

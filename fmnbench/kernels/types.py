"""Argument types shared by the kernels: NumPy arrays passed as Taichi ndarrays."""

import taichi as ti

f64_1d = ti.types.ndarray(dtype=ti.f64, ndim=1)
f64_2d = ti.types.ndarray(dtype=ti.f64, ndim=2)
u64_1d = ti.types.ndarray(dtype=ti.u64, ndim=1)
u64_2d = ti.types.ndarray(dtype=ti.u64, ndim=2)
i8_1d = ti.types.ndarray(dtype=ti.i8, ndim=1)
i32_1d = ti.types.ndarray(dtype=ti.i32, ndim=1)
i32_2d = ti.types.ndarray(dtype=ti.i32, ndim=2)
i64_1d = ti.types.ndarray(dtype=ti.i64, ndim=1)
i64_2d = ti.types.ndarray(dtype=ti.i64, ndim=2)

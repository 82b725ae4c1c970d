"""A short launch path for Taichi kernels whose arguments are NumPy arrays and scalars.

Taichi's ``Kernel.__call__`` rebuilds, at every launch, the kernel's instance key from the
arguments (type checks, dtype conversions per array) and walks each argument through a
generic setter (argument packs, textures, matrices, PyTorch and Paddle tensors, an
``np.iinfo`` per array). For fmnbench's kernels (plain ndarrays of a primitive dtype and
scalars, no templates, no return value) that is ~0.1-0.3 ms per launch, most of the cost
of a small FMN (a 1000-agent frame of ``fmnbench track`` launches about ten kernels).

:func:`install` puts a wrapper in front of ``Kernel.__call__``: a launch whose arguments
have a *signature* (per argument: the NumPy dtype and dimension of an array, else the
Python type of a scalar, and the value of an ``int`` template argument, which selects the
compiled instance) seen before on that kernel, whose arrays are C-contiguous and
whose instance is still compiled (``ti.init`` or ``ti.reset`` clears them) sets the
arguments straight on the launch context and launches the same compiled kernel as
Taichi's path would. Anything else (a first launch of a signature, which also lets
Taichi check the arguments, keyword arguments, non-contiguous or oversized arrays,
templates of any other value than a plain ``int``, autodiff, kernels with a return value
that is not scalars or with ``print``) goes through Taichi's own ``__call__``. Arrays of
vectors or matrices of a primitive dtype (``ti.math.vec2``, whose dtype object is not
one of Taichi's primitive type objects but equals one) take the short path too. The
kernel, its instance and its arguments' values are Taichi's, so the results are bit for
bit the same. Checked against the Taichi versions in
:data:`fmnbench.core.frontend.CHECKED`; ``FMNBENCH_FAST_LAUNCH=0`` leaves Taichi as it is.
"""

from __future__ import annotations

import os

import numpy as np

from .validate import INT32_MAX

_state = {"installed": False}


def installed() -> bool:
    """Whether the short launch path is in effect in this process."""
    return _state["installed"]


def data_pointer_reader():
    """A function of a NumPy array that returns its data pointer, ``a.ctypes.data``.

    ``a.ctypes`` builds a ctypes helper object per call (~3-7 us, as much as setting the
    argument on the launch context); the pointer is the first field after the object
    header in NumPy's array struct (``PyArrayObject_fields.data``), read here straight from
    the object's memory (~0.6 us). That layout is checked once per process on arrays and
    views against ``a.ctypes.data``; where it does not hold, the reader is ``a.ctypes.data``.
    """
    import ctypes
    import sys

    read = ctypes.c_uint64.from_address
    offset = object.__basicsize__  # the header: refcount and type (more in debug builds)

    def fast(a):
        return read(id(a) + offset).value

    base = np.arange(64, dtype=np.float64)
    probes = (base, base[3:], base.reshape(8, 8)[2:], np.zeros((3, 2), np.int32),
              np.empty(0))
    if sys.maxsize == 2**63 - 1 and all(fast(a) == a.ctypes.data for a in probes):
        return fast
    return lambda a: int(a.ctypes.data)


def install() -> bool:
    """Wrap ``Kernel.__call__`` with the short path (once per process); returns whether it is
    in effect (False for ``FMNBENCH_FAST_LAUNCH=0`` or an unchecked Taichi version)."""
    if _state["installed"]:
        return True
    if os.environ.get("FMNBENCH_FAST_LAUNCH", "1") == "0":
        return False
    import taichi as ti
    from taichi.lang import impl, kernel_impl, runtime_ops
    from taichi.lang.enums import Layout
    from taichi.lang.exception import handle_exception_from_cpp
    from taichi.lang.matrix import MatrixType
    from taichi.lang.util import cook_dtype
    from taichi.types import ndarray_type, primitive_types, template
    from taichi.types.utils import is_signed

    from .frontend import CHECKED

    if tuple(ti.__version__[:2]) not in CHECKED:
        return False
    data_of = data_pointer_reader()
    kernel_cls = kernel_impl.Kernel
    if getattr(kernel_cls.__call__, "_fmnbench_fast", False):
        _state["installed"] = True
        return True
    taichi_call = kernel_cls.__call__
    real_ids = primitive_types.real_type_ids
    int_ids = primitive_types.integer_type_ids
    prim_ids = primitive_types.type_ids
    prim_types = tuple(primitive_types.all_types)

    def is_primitive(dtype):
        # an element dtype cooked at ti.init (``vec2``'s f64) is a new object equal to f64
        return id(dtype) in prim_ids or any(dtype == t for t in prim_types)

    def setters_of(kernel):
        """Per argument: an int for an ndarray (0 for a primitive dtype, else the axes of
        its vector or matrix elements, which trail in NumPy), "f" (real) or "i" (signed
        integer) for a scalar, "t" for a template, or None when the kernel does not qualify
        (a return value that is not primitive scalars, other argument types)."""
        if not all(id(r) in prim_ids for r in kernel.return_type or ()):
            return None
        out = []
        for arg in kernel.arguments:
            anno = arg.annotation
            if isinstance(anno, template):
                out.append("t")
            elif isinstance(anno, ndarray_type.NdarrayType):
                if anno.dtype is None:
                    return None
                if id(anno.dtype) in prim_ids:
                    out.append(0)
                elif (anno.layout == Layout.AOS and isinstance(anno.dtype, MatrixType)
                      and is_primitive(anno.dtype.dtype)):
                    out.append(anno.dtype.ndim)  # vector/matrix elements: trailing axes
                else:
                    return None
            elif id(anno) in real_ids:
                out.append("f")
            elif id(anno) in int_ids and is_signed(cook_dtype(anno)):
                out.append("i")
            else:
                return None
        return tuple(out)

    def signature(args, setters):
        """Per argument: an array's dtype and dimension (and its element's shape, the
        trailing axes, for vector or matrix elements), else the scalar's type; a template's
        value with its type (a plain ``int`` only takes the short path)."""
        return tuple(((a.dtype.num, a.ndim, a.shape[a.ndim - k:] if type(k) is int and k
                       else None) if type(a) is np.ndarray
                      else (type(a), a if type(a) is int else None) if k == "t"
                      else type(a))
                     for a, k in zip(args, setters))

    def fast_call(self, *args, **kwargs):
        plan = self.__dict__.get("_fmnbench_plan")
        if plan is None:
            plan = self._fmnbench_plan = {"setters": setters_of(self), "keys": {}}
        setters = plan["setters"]
        runtime = self.runtime
        if (kwargs or setters is None or len(args) != len(setters) or self.has_print
                or self.autodiff_mode != kernel_impl.AutodiffMode.NONE
                or runtime.fwd_mode_manager or runtime.target_tape):
            return taichi_call(self, *args, **kwargs)
        sig = signature(args, setters)
        key = plan["keys"].get(sig)
        t_kernel = self.compiled_kernels.get(key) if key is not None else None
        if t_kernel is None:  # Taichi's path: checks, compiles, launches; then remember
            ret = taichi_call(self, *args)
            plan["keys"][sig] = self.ensure_compiled(*args)
            return ret
        ctx = t_kernel.make_launch_context()
        i = -1  # the launch context's slot: templates have none
        for kind, v in zip(setters, args):
            if kind == "t":  # compiled into the instance (its value is in the signature)
                if type(v) is not int:
                    return taichi_call(self, *args)
                continue
            i += 1
            if type(kind) is int:  # an array; kind: its element's axes
                if (type(v) is not np.ndarray or not v.flags.c_contiguous
                        or v.size > INT32_MAX):  # (Taichi ndarrays, subclasses: its path)
                    return taichi_call(self, *args)
                shape = v.shape[:-kind] if kind else v.shape
                ctx.set_arg_external_array_with_shape((i,), data_of(v), v.nbytes,
                                                      shape, 0)
            elif kind == "f":
                ctx.set_arg_float((i,), float(v))
            else:
                ctx.set_arg_int((i,), int(v))
        try:
            prog = impl.get_runtime().prog
            data = prog.compile_kernel(prog.config(), prog.get_device_caps(), t_kernel)
            prog.launch_kernel(data, ctx)
        except Exception as e:  # as Taichi's launch reports it
            raise handle_exception_from_cpp(e) from None
        returns = self.return_type
        if not returns:
            return None
        runtime_ops.sync()
        ret = [self.construct_kernel_ret(ctx, r, (i,)) for i, r in enumerate(returns)]
        return ret[0] if len(ret) == 1 else ret

    fast_call._fmnbench_fast = True
    fast_call.__wrapped__ = taichi_call
    kernel_cls.__call__ = fast_call
    _state["installed"] = True
    return True

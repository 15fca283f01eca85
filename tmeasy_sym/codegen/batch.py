"""A CasADi Function compiled as a C loop over N points, called with NumPy buffers.

:func:`compiled_batch` writes the C code of a Function (CasADi's code
generator) and a loop around it,

.. code-block:: c

    #pragma omp parallel for num_threads(threads) schedule(static)
    for (i = 0; i < n; ++i) kernel(arg_i, res_i, iw, w, 0);

where a *varying* input ``k`` (size m) of point ``i`` is row ``i`` of a C
contiguous n x m array and a *shared* input is one vector for every point;
every output is an n x (its size) array.  The library is compiled once
(``-O2 -fPIC -shared``, with ``-fopenmp`` where the compiler takes it, else
without: the loop then runs on one thread) into the kernel cache
(:mod:`tmeasy_sym.codegen.kernel_cache`: named by the SHA-256 of its source
and the compiler command, verified by the digest of its bytes before it is
loaded, compiled once by concurrent processes), so another process with the
same model structure loads it without compiling; it is called through
:mod:`ctypes` (the GIL is released during the call).

The kernels hold no state: several threads may call one at once.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import ParameterError, TMeasyError
from .kernel_cache import (
    CACHE_ENV,
    KernelBuildError,
    compiled_library,
    compiled_library_path,
    kernel_cache_dir,
)

#: The kernel cache's names, here too for the callers of this module.
__all__ = [
    "CACHE_ENV",
    "CompiledBatch",
    "KernelBuildError",
    "compiled_batch",
    "compiled_library",
    "compiled_library_path",
    "dense_kernel",
    "kernel_cache_dir",
    "loop_source",
]


def dense_kernel(F: ca.Function, name: str = "kernel") -> ca.Function:
    """``F`` as an SX Function called ``name`` with dense column outputs.

    Inputs must be dense column vectors (scalars included); structurally
    zero output entries become explicit zeros, so each point's output is one
    contiguous row of the result.
    """
    for i in range(F.n_in()):
        sp = F.sparsity_in(i)
        if not (sp.is_dense() and sp.is_column()):
            raise ParameterError(f"{F.name()}.{F.name_in(i)}", sp.dim(), "must be a dense column")
    args = [ca.SX.sym(F.name_in(i), F.size1_in(i)) for i in range(F.n_in())]
    outs = [ca.densify(ca.vec(o)) for o in F.call(args)]  # a list for one output too
    return ca.Function(name, args, outs, F.name_in(), F.name_out(), {"cse": True})


def loop_source(kernel: ca.Function, varying: tuple[int, ...]) -> str:
    """C of ``kernel`` (CasADi's generator) and ``tmeasy_batch``, its loop over n points."""
    gen = ca.CodeGenerator("batch.c", {"with_header": False})
    gen.add(kernel)
    name = kernel.name()
    sizes = dict(
        arg=max(kernel.sz_arg(), 1),
        res=max(kernel.sz_res(), 1),
        iw=max(kernel.sz_iw(), 1),
        w=max(kernel.sz_w(), 1),
    )
    inputs = "\n".join(
        f"    arg[{k}] = in[{k}]" + (f" + i * {kernel.nnz_in(k)};" if k in varying else ";")
        for k in range(kernel.n_in())
    )
    outputs = "\n".join(
        f"    res[{k}] = out[{k}] + i * {kernel.nnz_out(k)};" for k in range(kernel.n_out())
    )
    loop = f"""
#ifdef _OPENMP
#include <omp.h>
#endif

CASADI_SYMBOL_EXPORT int tmeasy_batch_openmp(void) {{
#ifdef _OPENMP
  return 1;
#else
  return 0;
#endif
}}

/* Evaluate {name} at n points; returns the number of failed points. */
CASADI_SYMBOL_EXPORT long tmeasy_batch(long n, const casadi_real **in, casadi_real **out,
                                       int threads) {{
  long failed = 0;
  long i;
  (void)threads;
#ifdef _OPENMP
  #pragma omp parallel for num_threads(threads) schedule(static) reduction(+:failed)
#endif
  for (i = 0; i < n; ++i) {{
    const casadi_real *arg[{sizes["arg"]}];
    casadi_real *res[{sizes["res"]}];
    casadi_int iw[{sizes["iw"]}];
    casadi_real w[{sizes["w"]}];
{inputs}
{outputs}
    if ({name}(arg, res, iw, w, 0)) failed += 1;
  }}
  return failed;
}}
"""
    return gen.dump() + loop


@dataclass(frozen=True, slots=True)
class CompiledBatch:
    """A loaded batch kernel (:func:`compiled_batch`).

    Attributes
    ----------
    path : Path
        The shared library.
    openmp : bool
        Whether the loop was compiled with OpenMP (else it runs on one thread).
    n_in, n_out : int
        Number of inputs and outputs of the kernel.
    varying : tuple of int
        Inputs given per point (the others are shared by every point).
    nnz_in, nnz_out : tuple of int
        Sizes of each input and output of one point.
    """

    path: Path
    openmp: bool
    n_in: int
    n_out: int
    varying: tuple[int, ...]
    nnz_in: tuple[int, ...]
    nnz_out: tuple[int, ...]
    _call: object = field(repr=False)

    def __call__(self, inputs, n: int, threads: int = 1) -> list[np.ndarray]:
        """Evaluate at ``n`` points.

        Parameters
        ----------
        inputs : sequence of array
            One per kernel input: a varying one of shape (n, size) (or (n,) for
            a scalar), a shared one of shape (size,).
        n : int
            Number of points.
        threads : int
            OpenMP threads (ignored without OpenMP).

        Returns
        -------
        list of ndarray, one (n, size) array per output.
        """
        buffers = []
        for k, value in enumerate(inputs):
            rows = n if k in self.varying else 1
            a = np.ascontiguousarray(value, dtype=np.float64)
            if a.size != rows * self.nnz_in[k]:
                raise ParameterError(f"input {k}", a.shape, f"needs {rows} x {self.nnz_in[k]}")
            buffers.append(a)
        outs = [np.empty((n, m)) for m in self.nnz_out]
        pointer = ctypes.POINTER(ctypes.c_double)
        arg = (pointer * max(self.n_in, 1))(*(b.ctypes.data_as(pointer) for b in buffers))
        res = (pointer * max(self.n_out, 1))(*(o.ctypes.data_as(pointer) for o in outs))
        failed = self._call(n, arg, res, max(1, int(threads)))
        if failed:
            raise TMeasyError(f"the compiled kernel failed at {failed} of {n} points")
        return outs


def compiled_batch(
    F: ca.Function, varying: tuple[int, ...], compiler: str | None = None
) -> CompiledBatch:
    """``F`` compiled as a C loop (see the module docstring), from the cache when there.

    Parameters
    ----------
    F : casadi.Function
        Dense column inputs (:func:`dense_kernel` is applied).
    varying : tuple of int
        Indices of the inputs given per point.
    compiler : str, optional
        C compiler (default :func:`~tmeasy_sym.codegen.generate.find_compiler`).

    Raises
    ------
    ParameterError
        No C compiler is found (field ``CC``).
    KernelBuildError
        The compiler failed, the cache folder cannot be written, or the
        library does not load after a rebuild (:func:`compiled_library`).
    """
    kernel = dense_kernel(F)
    source = loop_source(kernel, tuple(varying))
    symbols = ("tmeasy_batch", "tmeasy_batch_openmp")
    what = f"the batch kernel of {F.name()}"
    lib = compiled_library(F.name(), source, compiler, symbols, what=what)
    call = lib.tmeasy_batch
    call.restype = ctypes.c_long
    call.argtypes = [ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int]
    return CompiledBatch(
        path=Path(lib._name),
        openmp=bool(lib.tmeasy_batch_openmp()),
        n_in=kernel.n_in(),
        n_out=kernel.n_out(),
        varying=tuple(varying),
        nnz_in=tuple(kernel.nnz_in(k) for k in range(kernel.n_in())),
        nnz_out=tuple(kernel.nnz_out(k) for k in range(kernel.n_out())),
        _call=call,
    )

"""The per-sample Function as generated C, compiled once into the kernel cache.

:func:`compiled_step` generates C for ``nmpc_step`` (:mod:`ocp.control.step`)
with CasADi's CodeGenerator, compiles it through
:func:`tmeasy_sym.codegen.kernel_cache.load_compiled` (named by the SHA-256
of the source: verified before it is loaded, compiled once per machine) and
returns a :class:`CompiledStep`, which calls the C function through ctypes
with its work arrays allocated once: a call costs the C function plus a few
microseconds of ctypes, not CasADi's ~100 us per call from Python.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import casadi as ca
import numpy as np

from tmeasy_sym.codegen.kernel_cache import load_compiled

_real_p = ctypes.POINTER(ctypes.c_double)


class CompiledStep:
    """A loaded ``nmpc_step`` library, called with numpy arrays.

    Parameters
    ----------
    path : Path
        The library.
    function : casadi.Function
        The Function it was generated from (its input and output sizes).
    """

    def __init__(self, path: Path, function: ca.Function) -> None:
        lib = ctypes.CDLL(str(path))
        name = function.name()
        if lib[f"{name}_casadi_int_size"]() != 8:
            raise RuntimeError(f"{path}: casadi_int is not 64 bits")
        int_t = ctypes.c_longlong
        self._call = lib[name]
        self._call.restype = ctypes.c_int
        sizes = [int_t() for _ in range(4)]
        lib[f"{name}_work"](*[ctypes.byref(s) for s in sizes])
        n_arg, n_res, n_iw, n_w = (s.value for s in sizes)
        self._checkout = lib[f"{name}_checkout"]
        lib[f"{name}_incref"]()
        self._mem = self._checkout()
        self.inputs = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        self.outputs = [np.zeros(function.nnz_out(i)) for i in range(function.n_out())]
        self._arg = (_real_p * max(n_arg, len(self.inputs)))()
        self._res = (_real_p * max(n_res, len(self.outputs)))()
        for i, a in enumerate(self.inputs):
            self._arg[i] = a.ctypes.data_as(_real_p)
        for i, r in enumerate(self.outputs):
            self._res[i] = r.ctypes.data_as(_real_p)
        self._iw = (int_t * max(n_iw, 1))()
        self._w = (ctypes.c_double * max(n_w, 1))()
        self._lib = lib  # keep it loaded

    def __call__(self, *args) -> list[np.ndarray]:
        """The outputs (copies) for the inputs (arrays or floats, in order)."""
        self.load(*args)
        self.run()
        return [r.copy() for r in self.outputs]

    def load(self, *args) -> None:
        """Copy the inputs into the library's input buffers."""
        for buf, a in zip(self.inputs, args, strict=True):
            if type(a) is np.ndarray and a.shape == buf.shape and a.dtype == buf.dtype:
                buf[:] = a  # the loop's own vectors: no conversion
            else:
                buf[:] = np.ravel(np.asarray(a, dtype=float), order="F")

    def run(self) -> None:
        """One call of the C function on the loaded inputs (outputs in ``self.outputs``)."""
        if self._call(self._arg, self._res, self._iw, self._w, self._mem):
            raise RuntimeError("nmpc_step returned an error")


def c_source(function: ca.Function) -> str:
    """The C source of ``function`` (CasADi's CodeGenerator, no header)."""
    gen = ca.CodeGenerator(f"{function.name()}.c", {"with_header": False})
    gen.add(function)
    return gen.dump()


def compiled_step(function: ca.Function) -> CompiledStep:
    """``function`` as a compiled C library from the kernel cache (module docstring).

    Raises
    ------
    KernelBuildError, ParameterError
        As :func:`tmeasy_sym.codegen.kernel_cache.load_compiled` (no compiler,
        a failed build, an unwritable cache folder).
    """
    source = c_source(function)
    return load_compiled(
        "nmpc-step",
        source,
        lambda path: CompiledStep(path, function),
        what="the NMPC's per-sample step (estimator and real-time iteration)",
    )

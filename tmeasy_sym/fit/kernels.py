"""The fit's row Functions compiled to C (docs/model/fit.md#speed).

Every IPOPT iteration of a fit evaluates the tire at each row of the data
(about 500 for a .tir file): its values, their gradients in the fitted
values and, in the trail stage, the weighted sum of their Hessians.  These
are SX Functions of one row (:func:`.model.point_function` and its
derivatives) mapped over the rows, and CasADi's virtual machine spends most
of a fit's time in them.  Compiled, they run 7 (values) to 14 (gradients) times
faster (472 rows of the HMMWV file, -O2).

A row Function takes the template's full parameter vector as an input, so
its C source depends only on the tire's structure, the fitted names and the
quantities, not on the values: one library per such combination, compiled
once per machine (at -O1, :data:`LEVEL`) into the kernel cache
(:mod:`tmeasy_sym.codegen.kernel_cache`:
verified before it is loaded, rebuilt once when damaged, a note before and
after each compile) and loaded with ``casadi.external``.  The C code does
the VM's operations in the VM's order, so a fit gives the same numbers
either way (tests/unit/test_fit.py).

``jit``: True (a C compiler is needed), False (the VM), or "auto" (default:
compiled where a C compiler is found; :func:`tmeasy_sym.codegen.compiler.compiles`).
A compile that fails, or a cache folder that cannot be written, falls back
to the VM with one
:class:`~tmeasy_sym.codegen.kernel_cache.KernelFallbackWarning`.
"""

from __future__ import annotations

import hashlib

import casadi as ca

from ..cache import keyed_cache
from ..codegen.compiler import compiles, find_compiler
from ..codegen.kernel_cache import KernelBuildError, fallback_note, load_compiled

#: Their optimization level: on the HMMWV file under chrono8 -O1 compiles the five
#: kernels in 3.4 s against -O2's 4.6 s, and the fit runs as fast (8.7 s against 8.6 s;
#: -O0: 14.9 s).  ``$TMEASY_KERNEL_LEVEL`` overrides it, as for every kernel.
LEVEL = "O1"

#: The loaded row kernels of this process, by the SHA-256 of the SX Function.
_KERNELS = keyed_cache("fit row kernels", maxsize=32)


def row_kernel(F: ca.Function, jit, what: str) -> ca.Function:
    """``F`` (an SX Function of one row) compiled and loaded, or ``F`` itself when
    ``jit`` says not to compile (or the compile failed: a note says so).  ``what``
    names it in the notes of a compile."""
    if not compiles(jit):
        return F
    key = hashlib.sha256(F.serialize().encode()).hexdigest()
    return _KERNELS.get(key, lambda: _compiled(F, what))


def _compiled(F: ca.Function, what: str) -> ca.Function:
    gen = ca.CodeGenerator(f"{F.name()}.c")
    gen.add(F)
    name = F.name()
    try:
        return load_compiled(
            "fit-rows",
            gen.dump(),
            lambda path: ca.external(name, str(path)),
            find_compiler(),
            what=what,
            level=LEVEL,
        )
    except KernelBuildError as err:
        fallback_note(err, "the fit's rows run uncompiled (CasADi's VM)")
        return F

"""The C compiler and its flags, shared by every generated build and the kernel cache."""

from __future__ import annotations

import os
import shutil

from ..errors import ParameterError, TMeasyError


class BuildError(TMeasyError, RuntimeError):
    """The C compiler failed; the message holds the role and its messages."""


#: Flags of every generated C build beside the optimization level: no errno from
#: the math functions.  Without it GCC compiles each sqrt to the instruction, a
#: test of the argument and a library call that only sets errno for negative
#: arguments; the values are the same bit for bit.  The vehicle's step
#: (36 square roots) takes about 5 % less time (benchmarks/bench_vehicle.py).
MATH_FLAGS = ("-fno-math-errno",)


def optimization_flags(level: str = "O2") -> tuple[str, ...]:
    """Compiler flags of a generated C build at optimization ``level`` ("O2", "O3")."""
    return (f"-{level}", *MATH_FLAGS)


#: The default flags of the C builds.
C_FLAGS = optimization_flags("O2")


def find_compiler() -> str | None:
    """The C compiler: ``$CC`` if set, else the first of cc, gcc, clang on PATH."""
    names = [os.environ["CC"]] if os.environ.get("CC") else ["cc", "gcc", "clang"]
    return next((path for path in map(shutil.which, names) if path), None)


def check_jit(jit) -> None:
    """A ``jit`` option must be True, False or "auto" (ParameterError naming ``jit``)."""
    if not (isinstance(jit, bool) or jit == "auto"):
        raise ParameterError("jit", jit, 'must be True, False or "auto"')


def compiles(jit) -> bool:
    """Whether a ``jit`` option (:func:`check_jit`) compiles: True, False, or for "auto"
    whether a C compiler is found (:func:`find_compiler`)."""
    check_jit(jit)
    return find_compiler() is not None if jit == "auto" else jit


def required_compiler(compiler: str | None = None) -> str:
    """``compiler``, else :func:`find_compiler`'s.

    Raises
    ------
    ParameterError
        There is none (field ``CC``).
    """
    compiler = compiler or find_compiler()
    if compiler is None:
        raise ParameterError("CC", os.environ.get("CC"), "no C compiler found (cc, gcc, clang)")
    return compiler

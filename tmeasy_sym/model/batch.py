"""Batched evaluation: the steady-state and the dynamic tire at N points in one call.

A fleet simulation or a parameter-fitting loop evaluates the tire at many
points with one set of tire values.  :func:`steady_forces` (over the
physical slips sx, sy, or the normalized sxN, syN) and
:func:`tire_forces` take NumPy arrays of any length (numbers are broadcast)
and evaluate them through one of the backends

- ``"c"``: the Function compiled as one vectorized, branch-free C loop
  over the points, with OpenMP where the compiler has it
  (:mod:`tmeasy_sym.codegen.soa`; compiled once per tire structure into the
  kernel cache folder), or where the Function has an operation that loop
  does not write, the loop of single calls of ``"c-calls"``;
- ``"c-calls"``: the C loop that calls CasADi's generated function once
  per point (:mod:`tmeasy_sym.codegen.batch`; the kernel before the
  vectorized one);
- ``"exact"``: the vectorized loop of ``"c"`` with every division and step
  as the Function makes them (``reciprocals=False`` of
  :func:`~tmeasy_sym.codegen.soa.soa_batch`: bit for bit single calls),
  else ``"map"``, as ``"auto"`` falls back; for numbers that feed a
  solver whose path must not depend on the kernel's roundings (the braking
  OCP's baselines);
- ``"map"`` / ``"thread"``: CasADi's ``Function.map`` over the points,
  serial or with ``threads`` threads;
- ``"loop"``: one call of the Function per point (the reference);
- ``"auto"`` (default): ``"c"`` where a C compiler is found and compiles the
  kernel, else ``"map"``; a kernel that does not build or load (a compiler
  error, a cache folder that cannot be written) is noted once with a
  :class:`~tmeasy_sym.codegen.kernel_cache.KernelFallbackWarning`, while
  ``"c"`` raises a one-line
  :class:`~tmeasy_sym.codegen.kernel_cache.KernelBuildError` instead.

:func:`evaluate_outputs` evaluates the quarter car's named outputs along a
trajectory this way, for the integrators of :mod:`tmeasy_sym.sim` and
:mod:`tmeasy_sym.codegen.fixed_step`.

The module sits with the compiled kernels it dispatches to, above the
symbolic model (docs/architecture.md).  Every backend gives the results of
single calls of
:func:`physical_steady_force_function` (of
:func:`~tmeasy_sym.model.functions.steady_force_function` with
``normalized=True``) and of :func:`~tmeasy_sym.model.functions.tire_function`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from functools import partial

import casadi as ca
import numpy as np

from ..cache import cached, keyed_cache
from ..codegen.batch import compiled_batch
from ..codegen.kernel_cache import KernelBuildError, fallback_note
from ..codegen.soa import batch_kernel
from ..errors import ParameterError, TMeasyError
from ..params.layout import TireStructure, TireValues, tire_layout
from ..params.parameters import TireParameters
from ..road.friction import FrictionProfile
from .combined import load_ratio, normalizing_factors_of, steady_state_forces
from .functions import (
    TIRE_OUTPUTS,
    car_vector,
    quarter_car_function,
    steady_force_function,
    tire_function,
    tire_vector,
)

BACKENDS = ("auto", "c", "c-calls", "exact", "map", "thread", "loop")
_KERNELS = keyed_cache("batch kernels")
_FUNCTIONS = keyed_cache("batch functions")
#: Kernels that did not build ("auto" then maps instead of trying again).
_FAILED = keyed_cache("batch kernel failures")
#: A tire's structure and vector ``p`` by its values (:func:`_tire_inputs`).
_TIRES = keyed_cache("batch tire inputs")


def _tire_inputs(tire: TireParameters) -> tuple[TireStructure, np.ndarray]:
    """``TireStructure.of(tire)`` and ``tire_vector(tire)`` (read-only), made once
    per set of tire values: a call at few points otherwise spends about 0.1 ms on
    them (a frozen TireParameters is its own key)."""

    def build() -> tuple[TireStructure, np.ndarray]:
        vector = tire_vector(tire)
        vector.flags.writeable = False
        return TireStructure.of(tire), vector

    return _TIRES.get(tire, build)


def batch_inputs(
    values: dict[str, object], nonnegative: Sequence[str] = (), *, check: bool = True
) -> tuple[int, list[np.ndarray], bool]:
    """Checked, broadcast per-point inputs.

    Parameters
    ----------
    values : dict
        Name -> a number or a 1-d array; the arrays must share one length.
    nonnegative : names whose entries must be >= 0
    check : bool
        Check the entries here (else :func:`evaluate` does, given
        :class:`EntryRules`: the vectorized kernel as it reads them).

    Returns
    -------
    n : number of points (1 when every value is a number)
    arrays : one float array of length n per value
    scalar : True when every value was a number

    Raises
    ------
    ParameterError
        Naming the field: not numeric, not 1-d, of another length than the
        first array, not finite, or negative where it must not be.
    """
    arrays, n, first = {}, None, None
    for name, value in values.items():
        try:
            a = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(name, value, "must be a number or an array of numbers") from None
        if a.ndim > 1:
            raise ParameterError(name, f"shape {a.shape}", "must be a number or a 1-d array")
        if a.ndim == 1 and n is None:
            n, first = a.size, name
        elif a.ndim == 1 and a.size != n:
            rule = f"must have the length {n} of {first} (or be a number)"
            raise ParameterError(name, f"length {a.size}", rule)
        arrays[name] = a
    if check:
        EntryRules(arrays, tuple(nonnegative)).check()
    size = 1 if n is None else n
    return size, [np.broadcast_to(a, (size,)) for a in arrays.values()], n is None


def _check_entries(name: str, a: np.ndarray, nonnegative: bool) -> None:
    # A finite sum means finite entries (a NaN or an inf makes it NaN or inf); it
    # costs no temporary array, so the common case stays cheap at millions of points.
    if math.isfinite(a.sum()) and not (nonnegative and a.min(initial=0.0) < 0):
        return
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise ParameterError(name, float(a[bad[0]]), f"must be finite (entry {bad[0]})")
    low = np.flatnonzero(a < 0) if nonnegative else ()
    if len(low):
        raise ParameterError(name, float(a[low[0]]), f"must be >= 0 (entry {low[0]})")


@dataclass(frozen=True)
class EntryRules:
    """The entry checks of :func:`batch_inputs` not made yet: ``arrays`` (name ->
    the values, numbers or arrays as given, of the Function's first inputs, in
    order) must be finite, and those named in ``nonnegative`` >= 0."""

    arrays: dict[str, object]
    nonnegative: tuple[str, ...] = ()

    def check(self) -> None:
        """Raise the ParameterError of the first bad entry (see :func:`batch_inputs`)."""
        for name, a in self.arrays.items():
            _check_entries(name, np.ravel(np.asarray(a, dtype=float)), name in self.nonnegative)


def check_backend(backend: str, threads: int | None) -> int:
    """The thread count to use (``os.cpu_count()`` for None); refuses unknown backends."""
    if backend not in BACKENDS:
        raise ParameterError("backend", backend, f"must be one of {', '.join(BACKENDS)}")
    if threads is None:
        return os.cpu_count() or 1
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ParameterError("threads", threads, "must be an integer >= 1")
    return threads


def evaluate(
    key: Hashable,
    build: Callable[[], ca.Function],
    varying: tuple[int, ...],
    inputs: Sequence[np.ndarray],
    n: int,
    *,
    backend: str = "auto",
    threads: int | None = None,
    rules: EntryRules | None = None,
) -> list[np.ndarray]:
    """Evaluate the Function ``build()`` (cached under ``key``) at ``n`` points.

    Parameters
    ----------
    key : hashable
        What fixes the Function (e.g. its kind and the tire structure).
    build : callable
        Returns the Function (called once per key).
    varying : tuple of int
        Inputs given per point, each as an (n, size) or (n,) array; the other
        inputs are one vector shared by every point.
    inputs : sequence of arrays, one per input of the Function
    n : int
        Number of points.
    backend, threads : see the module docstring
    rules : EntryRules, optional
        Entry checks still to make: the vectorized kernel makes them as it
        reads the inputs (and on a fault ``rules.check()`` names the entry);
        any other backend first.

    Returns
    -------
    list of ndarray, one (n, size) array per output of the Function.
    """
    threads = check_backend(backend, threads)
    F = _FUNCTIONS.get(key, build)
    if n == 0:
        if rules is not None:
            rules.check()  # a number beside empty arrays is still checked
        return [np.empty((0, F.nnz_out(k))) for k in range(F.n_out())]
    if backend in ("auto", "c", "c-calls", "exact"):
        strict = backend in ("c", "c-calls")
        calls, exact = backend == "c-calls", backend == "exact"
        kernel = _kernel(key, F, varying, strict=strict, calls=calls, exact=exact)
        if kernel is not None:
            return _call_kernel(kernel, inputs, n, threads, rules)
        backend = "map"
    if rules is not None:
        rules.check()
    if backend == "loop":
        return _loop(F, varying, inputs, n)
    mapped = _mapped(key, F, n, "serial" if backend == "map" else "thread", threads)
    args = [np.reshape(a, (n, -1)).T if k in varying else a for k, a in enumerate(inputs)]
    return [np.array(v).T for v in mapped(*args)]


def _call_kernel(kernel, inputs, n: int, threads: int, rules: EntryRules | None):
    """``kernel(inputs, n, threads)``, with the entry checks of ``rules``: in the
    kernel where it makes them (:meth:`~tmeasy_sym.codegen.soa.SoaBatch.checked`),
    else before it."""
    if rules is None:
        return kernel(inputs, n, threads)
    if not hasattr(kernel, "checked"):
        rules.check()
        return kernel(inputs, n, threads)
    nonnegative = tuple(k for k, name in enumerate(rules.arrays) if name in rules.nonnegative)
    outs, bad = kernel.checked(inputs, n, threads, nonnegative)
    if bad:
        rules.check()  # raises, naming the entry
    return outs


def _kernel(key, F, varying, strict: bool, calls: bool = False, exact: bool = False):
    """The compiled kernel, or None ("auto" with no compiler or a failed build).

    "auto" notes a kernel that does not build (:func:`fallback_note`), once
    per fault, and then maps; "c" and "c-calls" raise (no compiler: a
    ParameterError on CC; else a one-line KernelBuildError).  ``calls``: the
    per-point loop (:func:`compiled_batch`), else :func:`batch_kernel`
    (``exact``: with every division as the Function's, ``reciprocals=False``).
    """
    full = (key, varying, calls, exact)
    if not strict and full in _FAILED:
        return None
    build = compiled_batch if calls else partial(batch_kernel, reciprocals=not exact)
    try:
        return _KERNELS.get(full, lambda: build(F, varying))
    except TMeasyError as err:  # no compiler, a failed build, an unwritable cache
        if strict:
            raise
        if isinstance(err, KernelBuildError):
            fallback_note(err, "evaluating with CasADi's Function.map, not the compiled kernel")
        _FAILED[full] = True
        return None


@cached()
def _mapped(key, F: ca.Function, n: int, mode: str, threads: int) -> ca.Function:
    return F.map(n) if mode == "serial" else F.map(n, "thread", threads)


def _loop(F: ca.Function, varying, inputs, n: int) -> list[np.ndarray]:
    outs = [np.empty((n, F.nnz_out(k))) for k in range(F.n_out())]
    for i in range(n):
        args = [a[i] if k in varying else a for k, a in enumerate(inputs)]
        for out, value in zip(outs, F(*args), strict=True):
            out[i] = np.array(value).ravel()
    return outs


def _result(values: np.ndarray, scalar: bool):
    return float(values[0, 0]) if scalar else values[:, 0]


def physical_steady_force_function(tire: TireParameters | TireStructure) -> ca.Function:
    """Steady-state forces over the physical slips: ``(sx, sy, Fz, p) -> (Fx, Fy)`` [N].

    sxN = sx/hx and syN = sy/hy with the normalizing factors hx, hy at the
    load Fz (docs/model/slip.md), then eq. 6, as ``tmeasy forces`` reads its
    ``--sx``/``--sy``.
    """
    sx, sy, Fz = ca.SX.sym("sx"), ca.SX.sym("sy"), ca.SX.sym("Fz")
    p = ca.SX.sym("p", tire_layout(tire).size)
    tv = TireValues.from_vector(tire, p)
    hx, hy = normalizing_factors_of(tv, load_ratio(tv, Fz))
    Fx, Fy = steady_state_forces(tv, sx / hx, sy / hy, Fz)
    return ca.Function(
        "tmeasy_steady_physical", [sx, sy, Fz, p], [Fx, Fy], ["sx", "sy", "Fz", "p"], ["Fx", "Fy"]
    )


def steady_forces(
    sx,
    sy,
    Fz,
    *,
    tire,
    normalized: bool = False,
    backend: str = "auto",
    threads: int | None = None,
) -> tuple:
    """Steady-state forces (Fx, Fy) [N] (eq. 6) at many points.

    Parameters
    ----------
    sx, sy : number or 1-d array
        Physical slips [-] of the literature and of Chrono, sx =
        -(vx - rD*Omega)/(rD*|Omega|), sy = -vy/(rD*|Omega|) (read as sxN =
        sx/hx, syN = sy/hy at the load Fz, like ``tmeasy forces``); with
        ``normalized=True`` the modified normalized slips sxN, syN (eqs. 4, 5).
    Fz : number or 1-d array
        Wheel load [N], >= 0.
    tire : TireParameters
    normalized : bool
        Take sxN, syN instead of sx, sy.
    backend : {"auto", "c", "c-calls", "map", "thread", "loop"}
    threads : int, optional
        Threads of the ``"c"`` and ``"thread"`` backends (default all cores).

    Returns
    -------
    (Fx, Fy) : arrays of the points' length, or floats when every input is a number.

    Raises
    ------
    ParameterError
        An input that is not finite, of another length, or a negative Fz
        (the message names the field); an unknown backend.
    """
    if not isinstance(normalized, bool):
        raise ParameterError("normalized", normalized, "must be True or False")
    names = ("sxN", "syN") if normalized else ("sx", "sy")
    values = {names[0]: sx, names[1]: sy, "Fz": Fz}
    n, arrays, scalar = batch_inputs(values, ("Fz",), check=False)
    structure, p = _tire_inputs(tire)
    build = steady_force_function if normalized else physical_steady_force_function
    outs = evaluate(
        ("steady", normalized, structure),
        lambda: build(structure),
        (0, 1, 2),
        [*arrays, p],
        n,
        backend=backend,
        threads=threads,
        rules=EntryRules(values, ("Fz",)),
    )
    return tuple(_result(o, scalar) for o in outs)


def tire_forces(
    vx, vy, Omega, Fz, xe, ye, rD, *, tire, backend: str = "auto", threads: int | None = None
) -> dict:
    """The dynamic tire (:func:`~tmeasy_sym.model.functions.tire_function`) at many points.

    Parameters
    ----------
    vx, vy : number or 1-d array
        Contact point velocity, longitudinal and lateral [m/s].
    Omega : number or 1-d array
        Wheel angular velocity [rad/s].
    Fz : number or 1-d array
        Wheel load [N], >= 0.
    xe, ye : number or 1-d array
        Tire deflections [m].
    rD : number or 1-d array
        Dynamic rolling radius [m], >= 0.
    tire : TireParameters
    backend, threads : as in :func:`steady_forces`

    Returns
    -------
    dict
        ``Fx``, ``Fy`` [N], ``dxe``, ``dye`` [m/s], ``sxN``, ``syN``, ``s``
        [-]: arrays of the points' length, or floats when every input is a number.
    """
    values = {"vx": vx, "vy": vy, "Omega": Omega, "Fz": Fz, "xe": xe, "ye": ye, "rD": rD}
    n, arrays, scalar = batch_inputs(values, ("Fz", "rD"), check=False)
    structure, p = _tire_inputs(tire)
    outs = evaluate(
        ("tire", structure),
        lambda: tire_function(structure),
        tuple(range(7)),
        [*arrays, p],
        n,
        backend=backend,
        threads=threads,
        rules=EntryRules(values, ("Fz", "rD")),
    )
    return {name: _result(o, scalar) for name, o in zip(TIRE_OUTPUTS, outs, strict=True)}


@cached()
def quarter_car_sx(
    structure: TireStructure, friction: FrictionProfile | None = None
) -> ca.Function:
    """The quarter car Function of a tire structure in SX (and friction profile), built once."""
    return quarter_car_function(structure, "SX", friction)


def evaluate_outputs(
    tire,
    car,
    alpha,
    X: np.ndarray,
    U: np.ndarray,
    friction: FrictionProfile | None = None,
    *,
    backend: str = "auto",
    vectors: tuple[np.ndarray, np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """Named outputs with units along a trajectory ``X`` (4 x N) with inputs ``U`` (2 x N).

    One evaluation of the quarter car over the whole grid (:func:`evaluate`):
    by default the Function compiled as a C loop (once per tire structure, on one thread), else
    ``Function.map``; ``backend`` as there.  ``vectors`` are
    (:func:`tire_vector`, :func:`car_vector`) when the caller has them already.
    """
    profile = () if friction is None else (friction,)
    structure = TireStructure.of(tire)
    vectors = vectors if vectors is not None else (tire_vector(tire), car_vector(car))
    n = X.shape[1]
    ode, Fx, TB, sxN, Fz, rOmega = evaluate(
        ("quarter_car", structure, friction),
        lambda: quarter_car_sx(structure, *profile),
        (0, 1, 2),
        [X.T, U[0], U[1], np.array([alpha], dtype=float), *vectors],
        n,
        backend=backend,
        threads=1,
    )
    return {
        "x [m]": X[0],
        "v [m/s]": X[1],
        "Omega [rad/s]": X[2],
        "xe [m]": X[3],
        "r*Omega [m/s]": rOmega[:, 0],
        "Fx [N]": Fx[:, 0],
        "TB [N m]": TB[:, 0],
        "TD [N m]": U[0],
        "TBmax [N m]": U[1],
        "sxN [-]": sxN[:, 0],
        "Fz [N]": Fz[:, 0],
        "dxe/dt [m/s]": np.ascontiguousarray(ode[:, 3]),
    }

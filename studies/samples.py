"""The hill's samples without derivatives: the chain of :mod:`studies.chain` on RODAS.

The Newton steps of the events (:func:`studies.events.refine_events`) and the
values of the hill outputs need the samples at given times only, no
derivatives.  :class:`RodasChain` integrates the pieces of the chain
(:func:`studies.chain.chain_function`: the phases cut at the sample times, the
torques linear in time within each phase) with the compiled RODAS loop of
:mod:`tmeasy_sym.codegen.variable_step`, one C call per piece at the study's
tolerances, and evaluates the ``SAMPLE_ROWS`` with the same probe; the points
of a batch run on :data:`THREADS` threads (the C loop releases the GIL and
holds no state).  The samples agree with IDAS's to about 1e-9 relative,
Newton needs fewer steps on them (they move less with the cuts), and a
Morris study of the creep runs about nine times as many samples per second
(``benchmarks/bench_gsa.py --fast-only``).

:func:`samples_function` chooses by :attr:`studies.options.SensitivityOptions.method`:
``"auto"`` RODAS where it builds (else IDAS, with one note when the kernel
fails to build), ``"idas"`` the IDAS chain mapped over the points.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import casadi as ca
import numpy as np

from tmeasy_sym.errors import SimulationError, TMeasyError
from tmeasy_sym.model.batch import quarter_car_sx
from tmeasy_sym.params.layout import TireStructure, model_layout
from tmeasy_sym.params.parameters import TireParameters
from tmeasy_sym.sim.scenario import Scenario

from .chain import _probe, chain_function, chain_lock
from .options import SensitivityOptions

#: Threads over the points of one call (those of the mapped IDAS chain, too).
THREADS = 2
#: First step of each piece, in the piece's normalized time.
FIRST_STEP = 1e-5

Samples = Callable[[np.ndarray, np.ndarray], np.ndarray]


def mapped(f: ca.Function, n: int) -> ca.Function:
    """``f`` mapped over ``n`` columns on :data:`THREADS` threads (itself for one)."""
    return f.map(n, "thread", THREADS) if n > 1 else f


def samples_function(
    tire: TireParameters,
    scenario: Scenario,
    phases: tuple[int, ...],
    options: SensitivityOptions,
    n: int = 1,
) -> Samples:
    """``(P (n_model, n), times (k, n)) -> samples (len(SAMPLE_ROWS), k*n)``.

    ``phases`` is :func:`studies.chain.sample_phases` of the times; the
    columns of the result are those of :func:`studies.chain.chain_function`
    mapped over the ``n`` points.  By ``options.method``: the
    :class:`RodasChain` or the IDAS chain (see the module docstring).
    """
    if options.method == "auto":
        chain = rodas_chain(tire, scenario, phases, options)
        if chain is not None:
            return chain
    chain = mapped(chain_function(tire, scenario, phases, options), n)

    def idas(P, times):
        with chain_lock(tire, options):
            return np.array(chain(P, times))

    return idas


def rodas_chain(tire, scenario, phases, options) -> RodasChain | None:
    """The :class:`RodasChain`, or None where the RODAS kernel does not build.

    No C compiler is a silent None; a compiler error or a cache folder that
    cannot be written is noted once (:func:`~tmeasy_sym.codegen.kernel_cache.fallback_note`).
    """
    from tmeasy_sym.codegen.kernel_cache import KernelBuildError, fallback_note
    from tmeasy_sym.codegen.variable_step import rodas_integrator

    structure = TireStructure.of(tire)
    try:
        call = rodas_integrator(quarter_car_sx(structure))
    except TMeasyError as err:  # no compiler, a failed build, an unwritable cache
        if isinstance(err, KernelBuildError):
            fallback_note(err, "the hill's samples by IDAS, not the compiled RODAS kernel")
        return None
    return RodasChain(call, structure, scenario, phases, options)


class RodasChain:
    """The samples of the chain at the sample times, by the compiled RODAS loop.

    Parameters
    ----------
    call : ctypes function
        ``tmeasy_rodas`` (:func:`~tmeasy_sym.codegen.variable_step.rodas_integrator`).
    structure : TireStructure
    scenario : Scenario
    phases : tuple of int
        Phase of each sample time (:func:`studies.chain.sample_phases`).
    options : SensitivityOptions
        ``reltol``, ``abstol`` and ``max_num_steps`` (per piece).
    """

    def __init__(self, call, structure, scenario, phases, options) -> None:
        self.call, self.scenario, self.phases, self.options = call, scenario, phases, options
        self.probe = _probe(structure)
        self.layout = model_layout(structure)
        self.x0 = np.array(scenario.initial_state(), dtype=float)

    def __call__(self, P: np.ndarray, times: np.ndarray) -> np.ndarray:
        P, times = np.asarray(P, dtype=float), np.asarray(times, dtype=float)
        if P.ndim == 1:
            P, times = P[:, None], times.reshape(-1, 1)
        columns = range(P.shape[1])
        if len(columns) == 1:
            return self.column(P[:, 0], times[:, 0])
        with ThreadPoolExecutor(THREADS) as pool:
            parts = pool.map(lambda j: self.column(P[:, j], times[:, j]), columns)
            return np.hstack(list(parts))

    def column(self, p_model: np.ndarray, times: np.ndarray) -> np.ndarray:
        """The samples (len(SAMPLE_ROWS), k) of one parameter vector at ``times`` [s]."""
        alpha, last = self.scenario.alpha, max(self.phases)
        x, t_prev, start, samples = self.x0, 0.0, 0.0, []
        p_tire, p_car = self.layout.part(p_model, "tire"), self.layout.part(p_model, "car")
        for index, phase in enumerate(self.scenario.phases[: last + 1]):
            TD0, TD1, TB0, TB1 = phase.torques
            stops = [(times[j], True) for j, k in enumerate(self.phases) if k == index]
            if index < last:
                stops.append((start + phase.duration, False))
            for t_next, sampled in stops:
                a, b = ((t - start) / phase.duration for t in (t_prev, t_next))
                TDb, TBb = TD0 + (TD1 - TD0) * b, TB0 + (TB1 - TB0) * b
                torques = (TD0 + (TD1 - TD0) * a, TDb, TB0 + (TB1 - TB0) * a, TBb)
                p = np.concatenate([torques, (t_next - t_prev, alpha), p_model])
                x = self._piece(x, p, phase.label, t_prev)
                t_prev = t_next
                if sampled:
                    extra = self.probe(x, TDb, TBb, alpha, p_tire, p_car)
                    samples.append(np.concatenate([x, np.array(extra).ravel()]))
            start += phase.duration
        return np.column_stack(samples)

    def _piece(self, x: np.ndarray, p: np.ndarray, label: str, t0: float) -> np.ndarray:
        """The state at the end of one piece (parameters ``p`` of ``car_phase_dae``)."""
        from tmeasy_sym.codegen.variable_step import MESSAGES

        out, counts = np.empty((2, x.size)), np.zeros(2, dtype=np.int64)
        x = np.ascontiguousarray(x)
        p = np.ascontiguousarray(p)
        opts = self.options
        status = self.call(
            _pointer(x), _pointer(p), 1, _pointer(out), opts.reltol, opts.abstol,
            FIRST_STEP, 1.0, opts.max_num_steps, _pointer(counts), x.size, 1,
        )  # fmt: skip
        if status != 0:
            raise SimulationError(
                f"RODAS failed in phase '{label}' after t = {t0:g} s: {MESSAGES[status]}"
            )
        return out[1].copy()


def _pointer(a: np.ndarray):
    return a.ctypes.data_as(ctypes.c_void_p)

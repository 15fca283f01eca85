"""The hill scenario as one MX graph in the model parameters, sampled at given times.

The phases of a :class:`~tmeasy_sym.sim.scenario.Scenario` are cut at the sample
times and each piece is one call of a single IDAS integrator of
:func:`tmeasy_sym.sim.simulation.phase_dae` (normalized time, duration ``T`` as a
parameter), chained symbolically: the state at the end of one piece is the
initial state of the next.  The sample times are inputs of the graph, so one
graph serves every parameter value whose events fall into the same phases.

At each sample the graph returns the ``SAMPLE_ROWS``: the state, the tire
force Fx and the time derivatives dFx/dt and dv/dt that the implicit-function
derivatives of event times need.  Its Jacobian with respect to chosen model
parameters is taken in forward mode: CasADi differentiates through each
integrator call with IDAS forward sensitivities.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

from tmeasy_sym.cache import DEFAULT_SIZE, cached, call_lock
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.combined import model_parameter_names
from tmeasy_sym.model.functions import quarter_car_function
from tmeasy_sym.params.layout import model_layout
from tmeasy_sym.params.parameters import TireParameters
from tmeasy_sym.sim.scenario import Scenario
from tmeasy_sym.sim.simulation import phase_dae, structure_key

from .options import SensitivityOptions

#: Rows of the sample matrix: state, tire force [N], dFx/dt [N/s], dv/dt [m/s^2].
SAMPLE_ROWS = ("x", "v", "Omega", "xe", "Fx", "dFx_dt", "dv_dt")


def segment_integrator(tire: TireParameters, options: SensitivityOptions) -> ca.Function:
    """IDAS integrator of one piece of a phase, tau from 0 to 1 (cached per structure)."""
    return _segment(structure_key(tire), options)


def chain_lock(tire: TireParameters, options: SensitivityOptions):
    """The lock to hold while calling any chain of this structure (see
    :func:`tmeasy_sym.cache.call_lock`): they all share one IDAS integrator."""
    return call_lock(segment_integrator(tire, options))


@cached()
def _segment(tire, options):
    # phase_dae is MX around an SX call; expanded to SX, the augmented DAE of
    # the forward sensitivities evaluates about twice as fast.
    dae = phase_dae(tire)
    f = ca.Function("phase_ode", [dae["x"], dae["t"], dae["p"]], [dae["ode"]]).expand()
    x, t = ca.SX.sym("x", dae["x"].numel()), ca.SX.sym("tau")
    p = ca.SX.sym("p", dae["p"].numel())
    sx_dae = {"x": x, "t": t, "p": p, "ode": f(x, t, p)}
    return ca.integrator("segment", "idas", sx_dae, 0.0, [1.0], options.idas())


@cached()
def _probe(tire):
    """(state, TD, TBmax, alpha, p_tire, p_car) -> the SAMPLE_ROWS after the state."""
    qc = quarter_car_function(tire, "SX")
    state = ca.SX.sym("state", 4)
    TD, TBmax, alpha = ca.SX.sym("TD"), ca.SX.sym("TBmax"), ca.SX.sym("alpha")
    p_tire = ca.SX.sym("p_tire", len(model_parameter_names(tire)))
    p_car = ca.SX.sym("p_car", qc.size1_in(5))
    out = qc(state, TD, TBmax, alpha, p_tire, p_car)
    ode, Fx = out[0], out[1]
    rate = ca.jtimes(Fx, state, ode)
    return ca.Function(
        "probe", [state, TD, TBmax, alpha, p_tire, p_car], [ca.vertcat(Fx, rate, ode[1])]
    )


def sample_phases(scenario: Scenario, times: Sequence[float]) -> tuple[int, ...]:
    """Index of the phase each sample time lies in (a phase owns its end point).

    Raises
    ------
    ParameterError
        The times are not increasing or lie outside (0, scenario end].
    """
    times = np.asarray(times, dtype=float)
    ends = np.cumsum([p.duration for p in scenario.phases])
    if times.size == 0 or np.any(np.diff(times) <= 0):
        raise ParameterError("times", times.tolist(), "must be a non-empty increasing sequence")
    if times[0] <= 0 or times[-1] > ends[-1] * (1 + 1e-12):
        raise ParameterError("times", times.tolist(), f"must lie in (0, {ends[-1]:g}] s")
    return tuple(int(min(np.searchsorted(ends, t), len(ends) - 1)) for t in times)


def chain_function(
    tire: TireParameters, scenario: Scenario, phases: tuple[int, ...], options: SensitivityOptions
) -> ca.Function:
    """``(p_model, times) -> samples`` (len(SAMPLE_ROWS) x len(times)), cached.

    ``phases`` is :func:`sample_phases` of the times the function will be
    called with; a time outside its phase gives a wrong (negative) duration.
    """
    return _chain(structure_key(tire), scenario, phases, options)


@cached(maxsize=4 * DEFAULT_SIZE)
def _chain(tire, scenario, phases, options):
    F = segment_integrator(tire, options)
    probe = _probe(tire)
    layout = model_layout(tire)
    P = ca.MX.sym("p_model", layout.size)
    times = ca.MX.sym("times", len(phases))
    x, t_prev, start, columns = ca.MX(ca.DM(scenario.initial_state())), 0.0, 0.0, []
    for index, phase in enumerate(scenario.phases):
        if index > max(phases):
            break
        TD0, TD1, TB0, TB1 = phase.torques

        def torques(t, phase=phase, start=start, lo=(TD0, TB0), hi=(TD1, TB1)):
            w = (t - start) / phase.duration
            return lo[0] + (hi[0] - lo[0]) * w, lo[1] + (hi[1] - lo[1]) * w

        end = start + phase.duration
        stops = [(times[j], j) for j, k in enumerate(phases) if k == index]
        if index < max(phases):
            stops.append((end, None))
        for t_next, j in stops:
            (TDa, TBa), (TDb, TBb) = torques(t_prev), torques(t_next)
            p = ca.vertcat(TDa, TDb, TBa, TBb, t_next - t_prev, scenario.alpha, P)
            x = F(x0=x, p=p)["xf"]
            t_prev = t_next
            if j is not None:
                pt, pc = layout.part(P, "tire"), layout.part(P, "car")
                extra = probe(x, TDb, TBb, scenario.alpha, pt, pc)
                columns.append(ca.vertcat(x, extra))
        start = end
    return ca.Function(
        "hill_chain", [P, times], [ca.horzcat(*columns)], ["p_model", "times"], ["samples"]
    )


def chain_jacobian(
    tire: TireParameters,
    scenario: Scenario,
    phases: tuple[int, ...],
    indices: tuple[int, ...],
    options: SensitivityOptions,
) -> ca.Function:
    """``(p_model, times, scale) -> (samples, jacobian)`` by forward sensitivities.

    ``jacobian`` is d vec(samples) / dq along ``p_model[indices] += scale*q``
    (column-major, one column per index), computed in forward mode only.
    """
    return _jacobian(structure_key(tire), scenario, phases, indices, options)


@cached(maxsize=4 * DEFAULT_SIZE)
def _jacobian(tire, scenario, phases, indices, options):
    chain = chain_function(tire, scenario, phases, options)
    n = chain.size1_in(0)
    P0 = ca.MX.sym("p_model", n)
    times = ca.MX.sym("times", chain.size1_in(1))
    scale = ca.MX.sym("scale", len(indices))
    q = ca.MX.sym("q", len(indices))
    E = np.zeros((n, len(indices)))
    E[list(indices), range(len(indices))] = 1.0
    y = chain(P0 + ca.mtimes(ca.DM(E), scale * q), times)
    J = ca.jacobian(ca.vec(y), q, {"allow_reverse": False})
    J0 = ca.substitute(J, q, ca.DM.zeros(len(indices)))
    y0 = ca.substitute(y, q, ca.DM.zeros(len(indices)))
    return ca.Function(
        "hill_chain_jac",
        [P0, times, scale],
        [y0, J0],
        ["p_model", "times", "scale"],
        ["samples", "jacobian"],
    )

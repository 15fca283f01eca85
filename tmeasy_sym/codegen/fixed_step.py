"""A fixed-step implicit integrator of the quarter car, for real-time loops.

IDAS cannot be code-generated, so a real-time loop needs its own scheme.
:func:`step_function` builds one symbolically, the theta method

    x+ = x + h*((1 - theta)*f(x) + theta*f(x+)),

solved with a FIXED number of Newton iterations from the guess x+ = x, each
with the analytic Jacobian I - h*theta*df/dx (a 4 x 4 solve that CasADi
writes out).  The default is the trapezoidal rule (theta = 1/2) with two
Newton iterations at h = 1 ms, because (figures of the paper's hill
maneuver, ``tests/integration/test_codegen_hill.py``):

- Stability.  The stiffest eigenvalue of df/dx along the maneuver is the
  brake's damping mode -dN/Theta = -417 1/s (2.4 ms); the wheel-tire
  torsional pair is about -58 +- 101i 1/s (r*sqrt(cx/Theta) = 116 rad/s).
  So |h*lambda| <= 0.42: both schemes are A-stable, and the trapezoidal
  factor of the brake mode, (1 - 0.21)/(1 + 0.21) = 0.65, does not ring
  (it would for |h*lambda| > 2, where implicit Euler's L-stability helps).
- Accuracy.  The trapezoidal rule is second order: at 1 ms it follows IDAS
  to 5e-5 m over the 100 s, and its frequency error on the 3.2 Hz hold
  oscillation is (omega*h)^2/12 = 3e-5.  Implicit Euler (first order) is
  7.7 mm off at the stop and 0.4 % off in the hold frequency.
- Newton.  Two iterations differ from the converged step by at most 3e-8 m
  and 2e-6 rad/s along the maneuver (three reach round-off; the first alone
  is the linearly implicit trapezoidal rule).  A third costs 60 % more time
  per step and changes nothing visible at this step size.

The torque program is held over each step at its value at the step's
midpoint t = (k + 1/2)*h: a phase boundary on the step grid is then exact,
one between grid points moves to the nearest one.  :func:`torque_program`
does the arithmetic of the generated driver ``main.c`` operation for
operation, so the C driver and :func:`simulate_fixed_step` (CasADi's
virtual machine) agree to round-off.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..errors import ParameterError
from ..model.functions import CAR_INPUTS, car_vector, quarter_car_function, tire_vector
from ..model.quarter_car import STATES
from ..params.parameters import QuarterCarParameters, TireParameters
from ..sim.results import SimulationResult
from ..sim.scenario import Scenario
from ..sim.simulation import evaluate_outputs

#: Weight theta of the new point in the theta method, per scheme.
SCHEMES = {"trapezoidal": 0.5, "implicit_euler": 1.0}
STEP_INPUTS = (*CAR_INPUTS, "h")
_CHUNK = 5000


@dataclass(frozen=True, slots=True, kw_only=True)
class StepOptions:
    """The fixed-step scheme.

    Attributes
    ----------
    scheme : str
        ``"trapezoidal"`` (default) or ``"implicit_euler"``.
    newton_iterations : int
        Fixed number of Newton iterations per step, >= 1.
    step : float
        Step size h [s], > 0.
    """

    scheme: str = "trapezoidal"
    newton_iterations: int = 2
    step: float = field(default=1e-3, metadata={"unit": "s"})

    def __post_init__(self) -> None:
        if self.scheme not in SCHEMES:
            raise ParameterError("scheme", self.scheme, f"must be one of {', '.join(SCHEMES)}")
        n = self.newton_iterations
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ParameterError("newton_iterations", n, "must be an integer >= 1")
        h = self.step
        if isinstance(h, bool) or not isinstance(h, (int, float)) or not 0 < h < math.inf:
            raise ParameterError("step", h, "must be a finite number > 0 [s]")

    @property
    def theta(self) -> float:
        """Weight of the new point (1/2 trapezoidal, 1 implicit Euler) [-]."""
        return SCHEMES[self.scheme]


def function_symbols(F: ca.Function) -> list[ca.SX]:
    """SX symbols shaped and named like the inputs of ``F``."""
    return [ca.SX.sym(n, F.size1_in(i)) for i, n in enumerate(F.name_in())]


def rhs_jacobian_function(tire: TireParameters) -> ca.Function:
    """``tmeasy_rhs_jac(state, TD, TBmax, alpha, p_tire, p_car) -> (ode, jac)``.

    The quarter car's right-hand side (x' [m/s], v' [m/s^2], Omega' [rad/s^2],
    xe' [m/s]) and its analytic Jacobian d ode/d state (4 x 4, SI units);
    inputs as in :func:`~tmeasy_sym.model.functions.quarter_car_function`.
    """
    F = quarter_car_function(tire, "SX")
    args = function_symbols(F)
    ode = F(*args)[0]
    jac = ca.jacobian(ode, args[0])
    return ca.Function(
        "tmeasy_rhs_jac", args, [ode, jac], F.name_in(), ["ode", "jac"], {"cse": True}
    )


def step_function(tire: TireParameters, options: StepOptions | None = None) -> ca.Function:
    """One step: ``tmeasy_step(state, TD, TBmax, alpha, p_tire, p_car, h) -> state_next``.

    The theta method of the module docstring with ``options.newton_iterations``
    Newton iterations from the guess state_next = state; TD, TBmax [N m] and
    alpha [rad] are held over the step of length h [s] (an input, so
    ``options.step`` is not built in).
    """
    options = options or StepOptions()
    rhs = rhs_jacobian_function(tire)
    args = function_symbols(rhs)
    state, rest = args[0], args[1:]
    h, theta = ca.SX.sym("h"), options.theta
    f0 = rhs(state, *rest)[0]
    z = state
    for _ in range(options.newton_iterations):
        fz, jz = rhs(z, *rest)
        residual = z - state - h * ((1 - theta) * f0 + theta * fz)
        z = z - ca.solve(ca.SX.eye(4) - h * theta * jz, residual)
    return ca.Function("tmeasy_step", [*args, h], [z], STEP_INPUTS, ["state_next"], {"cse": True})


def step_count(scenario: Scenario, step: float) -> int:
    """Number of steps of length ``step`` [s] that cover the scenario exactly.

    Raises :class:`ParameterError` when the duration is not a whole number
    of steps (to 1e-9 relative).
    """
    n = round(scenario.duration / step)
    if n < 1 or abs(n * step - scenario.duration) > 1e-9 * scenario.duration:
        raise ParameterError(
            "step", step, f"must divide the scenario duration {scenario.duration:g} s"
        )
    return n


def phase_table(scenario: Scenario) -> np.ndarray:
    """Rows (start [s], end [s], duration [s], TD0, TD1, TBmax0, TBmax1 [N m])."""
    rows, start = [], 0.0
    for phase in scenario.phases:
        end = start + phase.duration
        rows.append((start, end, phase.duration, *phase.torques))
        start = end
    return np.array(rows, dtype=float)


def torque_program(scenario: Scenario, step: float) -> np.ndarray:
    """TD and TBmax [N m] held over each step (2 x N), taken at the midpoints."""
    table = phase_table(scenario)
    t = (np.arange(step_count(scenario, step)) + 0.5) * step
    i = np.minimum(np.searchsorted(table[:, 1], t, side="right"), len(table) - 1)
    start, _, duration, TD0, TD1, TB0, TB1 = table[i].T
    u = (t - start) / duration
    return np.vstack([TD0 + (TD1 - TD0) * u, TB0 + (TB1 - TB0) * u])


def simulate_fixed_step(
    scenario: Scenario,
    *,
    tire: TireParameters,
    car: QuarterCarParameters,
    options: StepOptions | None = None,
) -> SimulationResult:
    """Integrate ``scenario`` with :func:`step_function` in CasADi's virtual machine.

    Returns a SimulationResult on the step grid t = k*h [s], k = 0 ... N;
    ``stats`` holds the wall time [s], the step count and the scheme.
    """
    options = options or StepOptions()
    U = torque_program(scenario, options.step)
    step = step_function(tire, options)
    x0 = np.array(scenario.initial_state(), dtype=float)
    p_tire, p_car = tire_vector(tire), car_vector(car)
    # mapaccum in chunks: building one over 1e5 steps takes seconds, over 5000 milliseconds
    n = U.shape[1]
    size = min(_CHUNK, n)
    chunk = step.mapaccum(size)
    states, x = [x0[:, None]], x0
    start = time.perf_counter()
    for k in range(0, n, size):
        u = U[:, k : k + size]
        F = chunk if u.shape[1] == size else step.mapaccum(u.shape[1])
        states.append(np.array(F(x, u[0], u[1], scenario.alpha, p_tire, p_car, options.step)))
        x = states[-1][:, -1]
    stats = {
        "wall_time_s": time.perf_counter() - start,
        "steps": n,
        "scheme": options.scheme,
        "newton_iterations": options.newton_iterations,
    }
    return fixed_step_result(scenario, tire, car, np.hstack(states), options.step, stats=stats)


def fixed_step_result(
    scenario: Scenario,
    tire: TireParameters,
    car: QuarterCarParameters,
    X: np.ndarray,
    step: float,
    *,
    every: int = 1,
    stats: dict | None = None,
) -> SimulationResult:
    """A SimulationResult of the states ``X`` (4 x M) at t = k*every*step [s].

    The inputs at a grid point are those of the step that ended there (of
    the first step at t = 0), as in :func:`~tmeasy_sym.sim.simulation.simulate`.
    """
    k = np.arange(X.shape[1]) * every
    U = torque_program(scenario, step)[:, np.maximum(k - 1, 0)]
    return SimulationResult(
        t=k * step,
        states={name: X[i] for i, name in enumerate(STATES)},
        outputs=evaluate_outputs(tire, car, scenario.alpha, X, U),
        stats=stats or {"wall_time_s": math.nan},
        success=True,
        message="integration finished",
        scenario=scenario,
    )

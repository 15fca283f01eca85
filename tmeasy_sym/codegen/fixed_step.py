"""Fixed-step integrators of the car models, for real-time loops.

IDAS cannot be code-generated, so a real-time loop needs its own scheme.
:func:`step_of` builds one step symbolically over any Function
``(state, inputs..., parameters) -> (ode, ...)`` (the quarter car, the
vertical car, a tire alone) and its analytic Jacobian J = d ode/d state:

- ``linear_trapezoidal`` (default): the linearly implicit trapezoidal rule
  x+ = x + h*(I - h/2*J(x))^-1 f(x), one right-hand side with its Jacobian
  and one linear solve per step.  Second order, A-stable, R(-inf) = -1;
- ``ros2``: the two-stage Rosenbrock-W method ROS2 (Verwer, Spee, Blom and
  Hundsdorfer 1999), gamma = 1 - 1/sqrt(2): second order for any W, L-stable,
  one Jacobian, one factorization and two solves, and a second right-hand side;
- ``trapezoidal`` and ``implicit_euler``: the theta method
  x+ = x + h*((1 - theta)*f(x) + theta*f(x+)) solved with a FIXED number of
  Newton iterations from x+ = x (the former default: two iterations);
- ``explicit_euler``, ``heun`` and ``explicit_rk4``: explicit Runge-Kutta of
  order 1, 2 and 4, no Jacobian; stable here only because |h*lambda| <= 0.42 (below), with no
  margin for a stiffer tire or brake.

The linear systems I - c*h*J are written out by :func:`block_solver`: block
triangular form, then Cramer's rule on the blocks (the quarter car's are
1 x 1 and 3 x 3, the position entering no derivative).  Figures of the
paper's hill maneuver at h = 1 ms (``tests/integration/test_codegen_hill.py``):

- Stability.  The stiffest eigenvalue of df/dx along the maneuver is the
  brake's damping mode -dN/Theta = -417 1/s (2.4 ms); the wheel-tire
  torsional pair is about -58 +- 101i 1/s (r*sqrt(cx/Theta) = 116 rad/s).
  So |h*lambda| <= 0.42: every scheme here is A-stable there, and the
  trapezoidal factor of the brake mode, (1 - 0.21)/(1 + 0.21) = 0.65, shared
  by the linearly implicit trapezoidal rule (the mode is linear), does not
  ring (it would for |h*lambda| > 2, where ROS2's L-stability helps).
- Accuracy.  The implicit second-order schemes follow IDAS to 5e-5 m over
  the 100 s (max |x - x_IDAS|: linear trapezoidal 5.1e-5 m, ROS2 4.2e-5 m,
  trapezoidal with two Newton iterations 4.8e-5 m); the frequency error on
  the 3.2 Hz hold oscillation is about (omega*h)^2/12 = 3e-5.  RK4 is no
  closer (5.2e-5 m: the brake's kinks and the held torques limit every
  scheme), Heun is 2.0e-4 m off; implicit Euler (first order) is 7.7 mm off
  at the stop and 0.4 % off in the hold frequency.
- Cost (C, -O2, ``benchmarks/bench_realtime.py``): the linearly implicit
  trapezoidal step costs about 1.2 right-hand sides with Jacobian, ROS2 about
  2, the trapezoidal rule with two Newton iterations about 2.5, Heun about 1
  (two right-hand sides one after the other) and RK4 about 2.4.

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
from ..model.batch import evaluate_outputs
from ..model.functions import CAR_INPUTS, car_vector, quarter_car_function, tire_vector
from ..model.quarter_car import STATES
from ..params.parameters import QuarterCarParameters, TireParameters
from ..sim.results import SimulationResult
from ..sim.scenario import Scenario
from .hoist import Hoisted, hoist

#: The fixed-step schemes: theta methods solved by Newton's method, linearly
#: implicit (Rosenbrock-W) methods with one Jacobian per step, explicit RK.
SCHEMES = {
    "trapezoidal": "theta = 1/2, Newton iterations on the analytic Jacobian",
    "implicit_euler": "theta = 1, Newton iterations on the analytic Jacobian",
    "linear_trapezoidal": "linearly implicit trapezoidal rule: one Jacobian, one solve",
    "ros2": "ROS2, gamma = 1 - 1/sqrt(2) (L-stable): one Jacobian, two solves",
    "explicit_euler": "forward Euler: one right-hand side, no Jacobian (LFDM's kind of step)",
    "heun": "explicit trapezoidal rule (Heun, RK2): two right-hand sides, no Jacobian",
    "explicit_rk4": "classical explicit Runge-Kutta of order 4: four right-hand sides",
}
THETA = {"trapezoidal": 0.5, "implicit_euler": 1.0}
#: gamma of the linearly implicit schemes (W = I - gamma*h*J).
GAMMA = {"linear_trapezoidal": 0.5, "ros2": 1.0 - 1.0 / math.sqrt(2.0)}
STEP_INPUTS = (*CAR_INPUTS, "h")
#: Inputs of the quarter car's step that stay fixed over a run (:mod:`.hoist`).
STEP_FIXED = ("alpha", "p_tire", "p_car", "h")
#: Those of its right-hand side with Jacobian (no step size).
RHS_FIXED = STEP_FIXED[:-1]
_CHUNK = 5000


@dataclass(frozen=True, slots=True, kw_only=True)
class StepOptions:
    """The fixed-step scheme.

    Attributes
    ----------
    scheme : str
        One of :data:`SCHEMES`: ``"linear_trapezoidal"`` (default),
        ``"ros2"``, ``"trapezoidal"``, ``"implicit_euler"``, ``"explicit_euler"``,
        ``"heun"`` or ``"explicit_rk4"``.
    newton_iterations : int
        Fixed number of Newton iterations per step of the theta methods,
        >= 1 (the other schemes take none and ignore it).
    step : float
        Step size h [s], > 0.
    """

    scheme: str = "linear_trapezoidal"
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
    def theta(self) -> float | None:
        """Weight of the new point of a theta method [-]; None for the others."""
        return THETA.get(self.scheme)

    @property
    def linearly_implicit(self) -> bool:
        """True for the Rosenbrock-W schemes (no Newton iteration)."""
        return self.scheme in GAMMA

    @property
    def explicit(self) -> bool:
        """True for the explicit Runge-Kutta schemes (no Jacobian)."""
        return self.scheme in ("explicit_euler", "heun", "explicit_rk4")

    @property
    def iterates(self) -> bool:
        """True for the theta methods, which take ``newton_iterations``."""
        return self.scheme in THETA


def function_symbols(F: ca.Function) -> list[ca.SX]:
    """SX symbols shaped and named like the inputs of ``F``."""
    return [ca.SX.sym(n, F.size1_in(i)) for i, n in enumerate(F.name_in())]


def with_jacobian(F: ca.Function, name: str = "rhs_jac") -> ca.Function:
    """``(state, ...) -> (ode, jac)`` from any ``F(state, ...) -> (ode, ...)``.

    ``jac`` = d ode / d state, the analytic Jacobian (SX, common
    subexpressions merged); the other inputs are those of ``F``.
    """
    args = function_symbols(F)
    ode = F(*args)[0]
    jac = ca.jacobian(ode, args[0])
    return ca.Function(name, args, [ode, jac], F.name_in(), ["ode", "jac"], {"cse": True})


def rhs_jacobian_function(tire: TireParameters) -> ca.Function:
    """``tmeasy_rhs_jac(state, TD, TBmax, alpha, p_tire, p_car) -> (ode, jac)``.

    The quarter car's right-hand side (x' [m/s], v' [m/s^2], Omega' [rad/s^2],
    xe' [m/s]) and its analytic Jacobian d ode/d state (4 x 4, SI units);
    inputs as in :func:`~tmeasy_sym.model.functions.quarter_car_function`.
    """
    return with_jacobian(quarter_car_function(tire, "SX"), "tmeasy_rhs_jac")


def block_solver(W: ca.SX, factorization: str = "qr"):
    """A solver ``b -> W^-1 b`` for the square SX matrix ``W``, written out.

    ``W`` is brought into block upper triangular form (Dulmage-Mendelsohn,
    :meth:`casadi.Sparsity.btf`) and solved by block back substitution;
    each diagonal block of size <= 3 is inverted by its adjugate over its
    determinant (Cramer's rule, one division), a larger one by CasADi's
    symbolic QR factorization (``factorization="qr"``) or by Gaussian
    elimination without pivoting (``"lu"``, :func:`lu_solver`: for W = I -
    gamma*h*J whose pivots stay away from zero; a shorter chain of
    operations than QR's square roots and divisions).  The block inverses
    are formed once, so further right-hand sides (ROS2's second stage) cost
    only the products.  CasADi's own ``solve`` factors the whole 4 x 4 of
    the quarter car by QR (188 operations); its blocks here are 1 x 1 and
    3 x 3 (the position enters no derivative): 80 operations.
    """
    if factorization not in ("qr", "lu"):
        raise ParameterError("factorization", factorization, "must be qr or lu")
    _, rows, cols, rowblock, colblock, _, _ = W.sparsity().btf()
    A = W[rows, cols]
    blocks = []
    for k in range(len(rowblock) - 1):
        r, c = range(rowblock[k], rowblock[k + 1]), range(colblock[k], colblock[k + 1])
        D = A[list(r), list(c)]
        if D.size1() <= 3:
            # adjugate times 1/det: one division instead of one per entry
            blocks.append((r, c, ca.adj(D) * (1 / ca.det(D)), None))
        elif factorization == "lu":
            blocks.append((r, c, None, lu_solver(D)))
        else:
            Q, R = ca.qr(D)
            blocks.append((r, c, Q, R))

    n = W.size2()
    # the documentation of btf says upper block triangular; a lower triangular
    # pattern comes back lower: substitute in whichever order the pattern has
    upper = any(A[list(r), c.stop :].nnz() for r, c, *_ in blocks)
    order = blocks[::-1] if upper else blocks

    def solve(b: ca.SX) -> ca.SX:
        bp, x = b[rows], [None] * n
        for r, c, Q, R in order:
            rhs = bp[list(r)]
            known = range(c.stop, n) if upper else range(c.start)
            if len(known):
                rhs = rhs - ca.mtimes(A[list(r), list(known)], ca.vertcat(*[x[j] for j in known]))
            if Q is None:
                y = R(rhs)
            else:
                y = ca.mtimes(Q, rhs) if R is None else ca.solve(R, ca.mtimes(Q.T, rhs))
            for i, j in enumerate(c):
                x[j] = y[i]
        out = [None] * n
        for j, col in enumerate(cols):
            out[col] = x[j]
        return ca.vertcat(*out)

    return solve


def lu_solver(D: ca.SX):
    """A solver ``b -> D^-1 b`` by Gaussian elimination without pivoting, written out.

    D = L U (Doolittle: L unit lower triangular), the structural zeros of D
    and of its fill-in skipped; one division per pivot (its reciprocal),
    formed once.  Without pivoting: for matrices whose leading pivots stay
    away from zero, as W = I - gamma*h*J for moderate h*J (the pivots near 1).
    """
    n = D.size1()
    a = [[D[i, j] for j in range(n)] for i in range(n)]
    nonzero = [[not D[i, j].is_zero() for j in range(n)] for i in range(n)]
    lower: dict[tuple[int, int], ca.SX] = {}
    inverse = []
    for k in range(n):
        inverse.append(1 / a[k][k])
        for i in range(k + 1, n):
            if not nonzero[i][k]:
                continue
            lower[i, k] = a[i][k] * inverse[k]
            for j in range(k + 1, n):
                if nonzero[k][j]:
                    a[i][j] = a[i][j] - lower[i, k] * a[k][j]
                    nonzero[i][j] = True

    def solve(b: ca.SX) -> ca.SX:
        y = [b[i] for i in range(n)]
        for i in range(n):
            for k in range(i):
                if (i, k) in lower:
                    y[i] = y[i] - lower[i, k] * y[k]
        x = [None] * n
        for i in reversed(range(n)):
            for j in range(i + 1, n):
                if nonzero[i][j]:
                    y[i] = y[i] - a[i][j] * x[j]
            x[i] = y[i] * inverse[i]
        return ca.vertcat(*x)

    return solve


def schur_solver(W: ca.SX, groups: tuple[tuple[int, ...], ...]):
    """A solver ``b -> W^-1 b`` by block elimination, for W whose ``groups`` are
    decoupled from each other (W[i, j] = 0 for i, j in different groups).

    W = [[A, B], [C, D]] with D (the groups) block diagonal: each block of D
    is inverted on its own (:func:`block_solver`'s adjugate for <= 3 x 3, its
    own block triangular form first; larger by the adjugate over the
    determinant, one division), then the Schur complement S = A - B D^-1 C of
    the rest is solved by :func:`block_solver`, and
    x_rest = S^-1 (b_rest - B D^-1 b_groups), x_groups = D^-1 (b_groups - C x_rest).
    The two-track vehicle's W is 24 x 24 with four 4 x 4 wheel blocks: the
    Schur complement is 8 x 8 (X, Y, psi, vx, vy, r and the two filter
    states) where :func:`block_solver` alone factors a 20 x 20 block.  The
    inverses and S^-1 are formed once: a second right-hand side costs products.
    """
    n = W.size1()
    blocked = [j for g in groups for j in g]
    if len(set(blocked)) != len(blocked) or not all(0 <= j < n for j in blocked):
        raise ParameterError("groups", groups, f"must be disjoint indices below {n}")
    for a, g in enumerate(groups):
        others = [j for b, h in enumerate(groups) if b != a for j in h]
        if others and (W[list(g), others].nnz() or W[others, list(g)].nnz()):
            raise ParameterError("groups", groups, "are coupled in W")
    rest = [j for j in range(n) if j not in set(blocked)]
    inverses = []
    for g in groups:
        D = W[list(g), list(g)]
        solve_block = block_solver(D)
        # the columns of D^-1, written out once
        inverses.append(ca.horzcat(*(solve_block(ca.SX.eye(len(g))[:, k]) for k in range(len(g)))))
    A, B, C = W[rest, rest], W[rest, blocked], W[blocked, rest]
    Dinv = ca.diagcat(*inverses)
    DinvC = ca.mtimes(Dinv, C)
    solve_rest = block_solver(A - ca.mtimes(B, DinvC))

    def solve(b: ca.SX) -> ca.SX:
        b_rest, b_blocked = b[rest], b[blocked]
        y = ca.mtimes(Dinv, b_blocked)
        x_rest = solve_rest(b_rest - ca.mtimes(B, y))
        x_blocked = y - ca.mtimes(DinvC, x_rest)
        out = [None] * n
        for i, j in enumerate(rest):
            out[j] = x_rest[i]
        for i, j in enumerate(blocked):
            out[j] = x_blocked[i]
        return ca.vertcat(*out)

    return solve


def _theta_step(rhs, state, rest, h, theta: float, iterations: int):
    """The theta method with ``iterations`` Newton iterations from z = state."""
    n = state.numel()
    f0 = rhs(state, *rest)[0]
    z = state
    for _ in range(iterations):
        fz, jz = rhs(z, *rest)
        residual = z - state - h * ((1 - theta) * f0 + theta * fz)
        z = z - block_solver(ca.SX.eye(n) - h * theta * jz)(residual)
    return z


def _rosenbrock_step(rhs, state, rest, h, scheme: str, solver=block_solver):
    """A linearly implicit step with W = I - gamma*h*J(state).

    ``linear_trapezoidal`` (gamma = 1/2): k = W^-1 f(x), x+ = x + h*k,
    second order, A-stable, R(-inf) = -1.  ``ros2`` (Verwer et al. 1999,
    gamma = 1 - 1/sqrt(2)): k1 = W^-1 f(x), k2 = W^-1 (f(x + h*k1) - 2*k1),
    x+ = x + h*(3/2*k1 + 1/2*k2), second order for any W, L-stable.  The
    factorization of W is written once (common subexpressions merged).
    """
    f0, jac = rhs(state, *rest)
    solve = solver(ca.SX.eye(state.numel()) - GAMMA[scheme] * h * jac)
    k1 = solve(f0)
    if scheme == "linear_trapezoidal":
        return state + h * k1
    f1 = rhs(state + h * k1, *rest)[0]
    k2 = solve(f1 - 2 * k1)
    return state + h * (1.5 * k1 + 0.5 * k2)


def _explicit_step(F, state, rest, h, scheme: str):
    """Forward Euler, Heun (RK2) or the classical RK4; stable only for h*lambda
    inside their regions (to -2, -2 and -2.79 on the real axis: the brake
    mode's -0.42 is; Euler's region, the disc |1 + z| <= 1, holds the least of
    an oscillating mode).  Euler is first order: one right-hand side a step,
    the cost of the explicit codes (LFDM) the real-time benchmarks compare to."""
    f = lambda y: F(y, *rest)[0]  # noqa: E731
    k1 = f(state)
    if scheme == "explicit_euler":
        return state + h * k1
    if scheme == "heun":
        return state + h / 2 * (k1 + f(state + h * k1))
    k2 = f(state + h / 2 * k1)
    k3 = f(state + h / 2 * k2)
    k4 = f(state + h * k3)
    return state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def step_of(
    F: ca.Function, options: StepOptions | None = None, name: str = "step", solver=block_solver
) -> ca.Function:
    """One fixed step of any ``F(state, ...) -> (ode, ...)``: ``(state, ..., h) -> state_next``.

    The inputs after ``state`` (controls, parameters) are held over the step
    of length h [s] (an input, so ``options.step`` is not built in).  Serves
    every car model: the quarter car, the vertical car, a tire alone.
    ``solver(W)`` gives the solver of the linearly implicit schemes' W
    (:func:`block_solver`, or a :func:`schur_solver` of the model's blocks).
    """
    options = options or StepOptions()
    args = function_symbols(F)
    state, rest, h = args[0], args[1:], ca.SX.sym("h")
    if options.explicit:
        z = _explicit_step(F, state, rest, h, options.scheme)
    elif options.linearly_implicit:
        z = _rosenbrock_step(with_jacobian(F), state, rest, h, options.scheme, solver)
    else:
        rhs = with_jacobian(F)
        z = _theta_step(rhs, state, rest, h, options.theta, options.newton_iterations)
    names = (*F.name_in(), "h")
    return ca.Function(name, [*args, h], [z], names, ["state_next"], {"cse": True})


def step_function(tire: TireParameters, options: StepOptions | None = None) -> ca.Function:
    """One step: ``tmeasy_step(state, TD, TBmax, alpha, p_tire, p_car, h) -> state_next``.

    The scheme of ``options`` (:data:`SCHEMES`) on the quarter car; TD,
    TBmax [N m] and alpha [rad] are held over the step of length h [s].
    """
    return step_of(quarter_car_function(tire, "SX"), options, "tmeasy_step")


def prepared_step(tire: TireParameters, options: StepOptions | None = None) -> Hoisted:
    """:func:`step_function` split by :func:`~tmeasy_sym.codegen.hoist.hoist`.

    ``tmeasy_step_prepare(alpha, p_tire, p_car, h) -> q`` once per run,
    ``tmeasy_step_prepared(state, TD, TBmax, q) -> state_next`` per step.
    """
    return hoist(step_function(tire, options), STEP_FIXED)


def prepared_rhs_jacobian(tire: TireParameters) -> Hoisted:
    """:func:`rhs_jacobian_function` split like :func:`prepared_step` (no h)."""
    return hoist(rhs_jacobian_function(tire), RHS_FIXED)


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

    The step is evaluated as the compiled driver evaluates it, through
    :func:`prepared_step` (its fixed part computed once), so that the two
    agree to the last bits.  Returns a SimulationResult on the step grid t = k*h [s], k = 0 ... N;
    ``stats`` holds the wall time [s], the step count and the scheme.
    """
    options = options or StepOptions()
    U = torque_program(scenario, options.step)
    hoisted = prepared_step(tire, options)
    x0 = np.array(scenario.initial_state(), dtype=float)
    q = hoisted.prepare(scenario.alpha, tire_vector(tire), car_vector(car), options.step)
    step = hoisted.prepared
    # mapaccum in chunks: building one over 1e5 steps takes seconds, over 5000 milliseconds
    n = U.shape[1]
    size = min(_CHUNK, n)
    chunk = step.mapaccum(size)
    states, x = [x0[:, None]], x0
    start = time.perf_counter()
    for k in range(0, n, size):
        u = U[:, k : k + size]
        F = chunk if u.shape[1] == size else step.mapaccum(u.shape[1])
        states.append(np.array(F(x, u[0], u[1], q)))
        x = states[-1][:, -1]
    stats = {
        "wall_time_s": time.perf_counter() - start,
        "steps": n,
        "scheme": options.scheme,
        "newton_iterations": options.newton_iterations if options.iterates else None,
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
        tire_name=tire.name,
    )

"""The launch's bound with the tire's force build-up: the wheel speed as a free control.

The point-mass bound (:class:`~.problem.LaunchBound`) lets the tire give
mu/mu0*FxM from t = 0.  The model's tire cannot: from rest its patch must
deflect by about FxM/cx first, and by eqs. 15 and 20 the force is
Fx = F(s)*(cx*xe + dx*vs)/(dx*vs + F(s)) (pure longitudinal slip, vs =
rD*Omega - v the slip velocity, F the characteristic at s = sxN): a
weighted mean of cx*xe and F(s), where the weight of F grows with vs.  A
large slip velocity builds the force fast but puts s beyond the peak, where
F falls towards FS.  How much distance that costs is a property of the
tire, not of a solver; :func:`tire_dynamics_bound` computes it.

The relaxation
--------------
The wheel is dropped: its speed Omega >= 0 becomes a control, any function
of time, so the drive torque's limit TDmax and the wheel's inertia Theta no
longer constrain it.  The chassis (m*dv/dt = Fx - m*g*sin(alpha)) and the
patch (xe's rate by eq. 20, Fx by eq. 15) keep the model's equations,
evaluated by the model's own Function (:func:`.problem.launch_model`) on a
table of (v, xe, sxN), Omega found from sxN by Newton's method on the
model's slip.  Every trajectory of the quarter car is one of the relaxed
problem, so the relaxed optimum bounds the launch's from above, at any
TDmax and Theta.

The relaxed optimum by dynamic programming
------------------------------------------
From rest, x(T) = int_0^T (T - t)*a(t) dt with a = dv/dt.  Where the model
goes from rest with Omega >= 0 the force stays at most FM (cx*xe <= FM:
xe's rate is negative where cx*xe > F(s)), so a <= a_grip; the table checks
it, and the reference a_ref is the larger of a_grip and the table's largest
a.  Hence x(T) <= a_ref*T^2/2 - L, with L the least of
int_0^t1 (T - t)*(a_ref - a) dt over the controls on [0, t1],
t1 = min(T, ``horizon``): the integrand is >= 0, so the part after t1 only
lowers x(T).  L comes from backward dynamic programming on a grid of
(v, xe) (bilinear interpolation of the value, explicit Euler steps of
``step`` s, the control sxN on a grid dense around the peak slip).  The
bound is min(point-mass bound, a_ref*T^2/2 - L): the torque's point mass
still holds for a rolling wheel.  For the minimum time to D the bound is
the T where a_ref*T^2/2 - L(T) = D (fixed-point iteration; L depends on T
only through the weight T - t).

Dynamic programming on a grid is a discretization of the relaxed problem,
not an inequality proven at every grid.  Measured (paper tire, flat, 2 s):
15.9055 m at the default :class:`BoundGrid`, 15.9083 with twice the speeds,
15.8919 with twice the deflections, 15.9056 with twice the slips; the
quarter car itself, with TDmax = 20000 N m, reaches 15.8976 m (the OCP's
answer replayed by IDAS), so the relaxed optimum lies within about 0.1 %
of the default's figure (hmmwv tire: 17.80 m, 17.79 to 17.81 over the same
refinements; the car with 20000 N m: 17.805 m).  That is enough to tell
the tire's share of the gap to the point-mass bound from the solver's and
the torque's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.checks import require_count, require_positive

from .problem import LaunchProblem, launch_bound, launch_model, load_functions, parameter_values

#: Newton steps for Omega from sxN (quadratic convergence from the rigid-wheel guess).
NEWTON_STEPS = 30
#: Fixed-point iterations of the minimum-time bound, and their tolerance [s].
TIME_ITERATIONS, TIME_TOLERANCE = 12, 1e-5


@dataclass(frozen=True, slots=True, kw_only=True)
class BoundGrid:
    """The dynamic programme's grid.

    Attributes
    ----------
    speeds, deflections, slips : int
        Grid points of v (0 ... a_ref*t1), of xe (from the start's
        deflection or 0 to FxM/cx) and of the control sxN (a quarter up to
        the peak slip sxM/hx, which is one of them, a quarter up to three
        times it, the rest up to 0.99/hx; four more below 0).
    step : float
        Time step [s] (explicit Euler).
    horizon : float
        t1 [s]: the build-up's window (the bound holds for any t1; a longer
        one tightens it where the build-up lasts longer).
    """

    speeds: int = 80
    deflections: int = 50
    slips: int = 40
    step: float = 1e-3
    horizon: float = 0.5

    def __post_init__(self) -> None:
        require_count("speeds", self.speeds, 4, 2000)
        require_count("deflections", self.deflections, 4, 2000)
        require_count("slips", self.slips, 8, 2000)
        require_positive("step", self.step)
        require_positive("horizon", self.horizon)
        if self.step > self.horizon / 4:
            rule = f"must be at most horizon/4 = {self.horizon / 4:g} s"
            raise ParameterError("step", self.step, rule)


@dataclass(frozen=True, slots=True, kw_only=True)
class TireDynamicsBound:
    """The bound of :func:`tire_dynamics_bound`.

    Attributes
    ----------
    distance_m, time_s : float or None
        The bound on the distance in T (the largest), or on the time to D
        (the smallest); the other is None.
    point_mass_m, point_mass_s : float or None
        The point-mass bound of the same goal.
    loss_m : float
        L: the distance the build-up costs at least (at the bound's T).
    a_ref : float
        The reference acceleration [m/s^2] (a_grip, or the table's largest).
    horizon_s : float
        t1.
    """

    distance_m: float | None
    time_s: float | None
    point_mass_m: float | None
    point_mass_s: float | None
    loss_m: float
    a_ref: float
    horizon_s: float


def slip_grid(peak: float, top: float, n: int) -> np.ndarray:
    """sxN grid of :class:`BoundGrid`: four points below 0, a quarter of ``n`` up to
    ``peak`` (one of them), a quarter up to 3*``peak``, the rest up to ``top``."""
    q = n // 4
    below = np.linspace(-peak, 0.0, 5)[:-1]
    rise = np.linspace(0.0, peak, q + 1)  # the peak itself a grid point: the hold
    fall = np.linspace(peak, 3.0 * peak, q + 1)[1:]
    far = np.linspace(3.0 * peak, top, n - 2 * q + 1)[1:]
    return np.concatenate([below, rise, fall, far])


def slip_function(f: ca.Function, p) -> ca.Function:
    """``(Omega, v) -> sxN``: the modified slip of the model ``f``
    (:func:`.problem.launch_model`) at the parameters ``p`` (it reads neither x nor xe)."""
    Om, v = ca.SX.sym("Om"), ca.SX.sym("v")
    return ca.Function("slip", [Om, v], [f(ca.vertcat(0, v, Om, 0), 0.0, p)[2]])


def wheel_speeds(f: ca.Function, p, speeds, slips, r: float, vN: float, hx: float) -> np.ndarray:
    """Omega [rad/s] where the model ``f`` (:func:`.problem.launch_model`) has the modified
    slip ``slips`` at the speeds ``speeds`` (arrays of one shape, flattened): Newton's method
    on the model's own slip output from the rigid wheel's guess; 0 where that needs
    Omega < 0 (sxN < -v/vN).

    Raises
    ------
    ParameterError
        A slip the method does not reach within 1e-8.
    """
    speeds, target = np.ravel(speeds), np.ravel(slips)
    Om, v = ca.SX.sym("Om"), ca.SX.sym("v")
    slip = slip_function(f, p)(Om, v)
    newton = ca.Function("newton", [Om, v], [slip, ca.jacobian(slip, Om)]).map(speeds.size)
    valid = speeds + target * vN >= 0.0
    omega = np.where(valid, (speeds + target * vN) / (r * (1.0 - target * hx)), 0.0)
    for _ in range(NEWTON_STEPS):
        value, slope = (np.array(out).ravel() for out in newton(omega, speeds))
        omega = omega - np.where(valid, (value - target) / slope, 0.0)
    miss = np.abs(np.array(newton(omega, speeds)[0]).ravel() - target)[valid]
    if miss.size and miss.max() > 1e-8:
        raise ParameterError("slips", int(target.size), "the slip grid has no wheel speed")
    return omega


@dataclass(frozen=True, slots=True, kw_only=True)
class Grids:
    """The model and the grids of a dynamic programme of the launch (:func:`grids`).

    ``model`` is :func:`.problem.launch_model`'s Function at the parameters ``p``;
    ``slip`` its ``(Omega, v) -> sxN``; ``t1`` the window [s], ``steps`` Euler steps
    of ``dt`` [s] over it; ``speeds`` (v [m/s]), ``deflections`` (xe [m]) and
    ``slips`` (sxN) the grids (:class:`BoundGrid`), ``omega`` [rad/s] the wheel
    speed of each (speed, slip) (:func:`wheel_speeds`); ``xe0`` [m] the start's
    deflection; ``a_grip`` [m/s^2] the grip's point-mass acceleration.
    """

    model: ca.Function
    p: np.ndarray
    slip: ca.Function
    t1: float
    steps: int
    dt: float
    speeds: np.ndarray
    deflections: np.ndarray
    slips: np.ndarray
    omega: np.ndarray
    xe0: float
    a_grip: float


def grids(problem: LaunchProblem, tire, car, grid: BoundGrid, t_max: float, point) -> Grids:
    """The :class:`Grids` of ``problem`` over t1 = min(``t_max``, horizon) [s];
    ``point`` its :class:`~.problem.LaunchBound`."""
    f, names = launch_model(tire)
    p = np.array(parameter_values(problem, tire, car), dtype=float)
    values = dict(zip(names, p, strict=True))
    q = {k: float(fn(p)) for k, fn in load_functions(tire).items()}
    cx, vN, hx, sxM, FxM = values["cx"], values["vN"], q["hx"], q["sxM"], q["FxM"]
    t1 = min(t_max, grid.horizon)
    steps = max(4, math.ceil(t1 / grid.step))
    xe0 = car.m * car.g * math.sin(problem.alpha) / cx
    vg = np.linspace(0.0, point.a_grip * t1 * 1.05 + 1e-3, grid.speeds)
    sg = slip_grid(sxM / hx, 0.99 / hx, grid.slips)
    V, S = np.meshgrid(vg, sg, indexing="ij")
    return Grids(
        model=f,
        p=p,
        slip=slip_function(f, p),
        t1=t1,
        steps=steps,
        dt=t1 / steps,
        speeds=vg,
        deflections=np.linspace(min(0.0, xe0), FxM / cx, grid.deflections),
        slips=sg,
        omega=wheel_speeds(f, p, V, S, car.r, vN, hx).reshape(V.shape),
        xe0=xe0,
        a_grip=point.a_grip,
    )


class _Programme:
    """The tables and the interpolation of one (problem, tire, car, grid): L(T) for any T."""

    def __init__(
        self, problem: LaunchProblem, tire, car, grid: BoundGrid, t_max: float, point
    ) -> None:
        g = grids(problem, tire, car, grid, t_max, point)
        f, p, vg, xg, sg = g.model, g.p, g.speeds, g.deflections, g.slips
        self.t1, self.dt, self.steps, self.xe0 = g.t1, g.dt, g.steps, g.xe0
        # tables over (v, xe, sxN)
        shape = (vg.size, xg.size, sg.size)
        VV = np.broadcast_to(vg[:, None, None], shape)
        XX = np.broadcast_to(xg[None, :, None], shape)
        OO = np.broadcast_to(g.omega[:, None, :], shape)
        m = VV.size
        X = np.vstack([np.zeros(m), VV.ravel(), OO.ravel(), XX.ravel()])
        xdot = np.array(f.map(m)(X, 0.0, p)[0])
        a = xdot[1].reshape(shape)
        rate = xdot[3].reshape(shape)
        # where sxN < 0 would need Omega < 0 the entry holds Omega = 0 (the wheel at rest),
        # a control of the relaxed problem too
        self.a_ref = max(g.a_grip, float(a.max()))
        self.excess = (self.a_ref - a) * self.dt  # the stage's (a_ref - a)*dt
        # the next state's cell and weights (the dynamics are autonomous: once)
        vn = np.clip(VV + self.dt * a, vg[0], vg[-1])
        xn = np.clip(XX + self.dt * rate, xg[0], xg[-1])
        fi = (vn - vg[0]) / (vg[1] - vg[0])
        i0 = np.minimum(fi.astype(np.int64), vg.size - 2)
        wi = fi - i0
        fj = (xn - xg[0]) / (xg[1] - xg[0])
        j0 = np.minimum(fj.astype(np.int64), xg.size - 2)
        wj = fj - j0
        nx = xg.size
        self.corners = [
            (i0 * nx + j0, (1 - wi) * (1 - wj)),
            ((i0 + 1) * nx + j0, wi * (1 - wj)),
            (i0 * nx + j0 + 1, (1 - wi) * wj),
            ((i0 + 1) * nx + j0 + 1, wi * wj),
        ]
        self.vg, self.xg = vg, xg

    def loss(self, T: float) -> float:
        """L(T) [m]: the least of int_0^t1 (T - t)*(a_ref - a) dt from rest."""
        value = np.zeros(self.vg.size * self.xg.size)
        for k in range(self.steps - 1, -1, -1):
            weight = max(T - (k + 0.5) * self.dt, 0.0)  # x(T) has no part after T
            nxt = sum(w * value[idx] for idx, w in self.corners)
            value = (weight * self.excess + nxt).min(axis=2).ravel()
        # the start: v = 0, xe = xe0 (bilinear in xe on the v = 0 row)
        row = value[: self.xg.size]
        return float(np.interp(self.xe0, self.xg, row))


def tire_dynamics_bound(
    problem: LaunchProblem, tire, car, *, grid: BoundGrid | None = None
) -> TireDynamicsBound:
    """The launch's bound with the tire's force build-up (module docstring).

    Raises
    ------
    ImpossibleLaunchError
        The car cannot start up the slope.
    ParameterError
        Bad input, naming the field.
    """
    if not isinstance(problem, LaunchProblem):
        raise ParameterError("problem", type(problem).__name__, "must be a LaunchProblem")
    grid = grid or BoundGrid()
    point = launch_bound(problem, tire, car)
    if problem.maximize_distance:
        T = problem.time
        dp = _Programme(problem, tire, car, grid, T, point)
        L = dp.loss(T)
        relaxed = 0.5 * dp.a_ref * T**2 - L
        return TireDynamicsBound(
            distance_m=min(point.distance_m, relaxed),
            time_s=None,
            point_mass_m=point.distance_m,
            point_mass_s=None,
            loss_m=L,
            a_ref=dp.a_ref,
            horizon_s=dp.t1,
        )
    D = problem.distance
    dp = _Programme(problem, tire, car, grid, point.time_s, point)
    T = math.sqrt(2.0 * D / dp.a_ref)
    for _ in range(TIME_ITERATIONS):
        L = dp.loss(T)
        new = math.sqrt(2.0 * (D + L) / dp.a_ref)
        done = abs(new - T) <= TIME_TOLERANCE
        T = new
        if done:
            break
    return TireDynamicsBound(
        distance_m=None,
        time_s=max(point.time_s, T),
        point_mass_m=None,
        point_mass_s=point.time_s,
        loss_m=L,
        a_ref=dp.a_ref,
        horizon_s=dp.t1,
    )

"""The stand-still slip handling: the wheel speed replaced by a slip variable, bounded.

Why
---
Near stand-still the tire's behaviour depends on the slip velocity
r*Omega - v relative to r*|Omega|*hx + vN, i.e. on millimetres per second,
while v and Omega are scaled by the whole manoeuvre's speed; and the
characteristic has its kink (the end of the C1 force curve's first
segment, where the optimum sits) at the slip sM.  The slip variable

    sigma = (r*Omega - v) / (r*Omega*hx + vN)            (Omega >= 0)

is the paper's modified slip sxN (eq. 4, driving positive), O(sM) at any
speed.  It is a change of variables only: the model is evaluated at the
exact r*Omega = (v + sigma*vN)/(1 - sigma*hx) (sigma*hx < 1), and
dsigma/dt follows by the chain rule.  Being an NLP variable it can be
bounded: |sigma| <= (1 - margin)*sM/hx keeps IPOPT on the smooth side of
the kink; in the ``onset`` window [0, onset] s the slip is free
(|sigma*hx| <= ``sigma_max``), because building the tire's force from rest
needs a slip *velocity*: the patch deflection xe must reach FM/cx
(1.8 cm for the paper's tire), and at a slip sM from rest the slip
velocity is only sM*vN/(1 - sM) (5.6 mm/s), so a bound from t = 0 on
throttles the launch for seconds.  ``wheel_speed`` and ``slip_variable``
are the two directions of the map.  (With (v, Omega) as NLP variables the
braking OCP's IPOPT cycled at the end of the stop for hundreds of
iterations: 1 to 8 of its 15 grid cases at the iteration limit at N = 60,
depending on the barrier and mesh settings.)

The quantities r, vN, hx and sM are parameters of the problem: each is a
number, the name of an entry of p, or a CasADi Function ``p -> value``
(e.g. sM at the load the car puts on the wheel), so the bound follows a
new parameter value without a rebuild.

A vehicle has one slip variable per wheel (a tuple of them as the
problem's ``slip``), and a wheel's v need not be a state: on a two-track
vehicle it is the longitudinal speed of the wheel's corner, vx - r*y_i in
the vehicle frame, given as a CasADi Function ``(x, p) -> v`` of the
model's states and parameters (:func:`speed_value`; its rate follows by
the chain rule, :func:`speed_rate`).  It must not depend on any wheel
state: the map from sigma to Omega needs v first.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.checks import require_nonnegative, require_positive

from .quantity import check_quantity, is_number, quantity

#: Largest sigma*hx allowed without a slip bound (the map to Omega needs sigma*hx < 1).
SIGMA_MAX = 0.9


def wheel_speed(v, sigma, r, vN, hx=1.0):
    """Omega [rad/s] from the speed v [m/s] and the slip variable sigma [-] (driving > 0)."""
    return (v + sigma * vN) / ((1.0 - sigma * hx) * r)


def slip_variable(v, Omega, r, vN, hx=1.0):
    """sigma [-] of the speed v [m/s] and the wheel speed Omega >= 0 [rad/s]."""
    return (r * Omega - v) / (r * Omega * hx + vN)


def slip_rate(v, Omega, dv, dOmega, r, vN, hx=1.0):
    """dsigma/dt [1/s] from dv/dt [m/s^2] and dOmega/dt [rad/s^2]."""
    den = r * Omega * hx + vN
    return (r * dOmega * (v * hx + vN) - dv * den) / (den * den)


@dataclass(frozen=True, slots=True, kw_only=True)
class SlipVariable:
    """Replace the wheel-speed state by the slip variable sigma (module docstring).

    Attributes
    ----------
    wheel : str
        The state Omega [rad/s].
    speed : str or casadi.Function
        v [m/s], the contact point's longitudinal speed: the name of a state,
        or a Function ``(x, p) -> v`` (scalar) of the model's states and
        parameters that does not depend on any wheel state (module
        docstring).
    radius, vN, hx, peak_slip : float, str or casadi.Function
        r [m], the fictitious velocity vN [m/s], the normalizing factor hx
        [-] and the peak slip sM [-] of the characteristic at the wheel's
        load: numbers, names of parameters, or Functions ``p -> value``.
    onset : float, str or casadi.Function
        The time [s] from 0 to which the slip is only held to
        |sigma*hx| <= sigma_max (0: bounded from the start), on the time
        scale of the solve's start (its end time); a quantity
        (:mod:`ocp.core.quantity`), evaluated at each solve's p.
    margin : float or None
        After the window |sigma| <= (1 - margin)*sM/hx; None: no slip bound
        (only |sigma*hx| <= sigma_max).
    sigma_max : float
        Largest |sigma*hx| (< 1: the map to Omega needs sigma*hx < 1).
    forward : bool
        Keep Omega >= 0 (v + sigma*vN >= 0) at every collocation point.
    variable : bool
        True: the NLP's wheel state is sigma (bounded as above).  False: the
        wheel state stays Omega and the slip bound after the window is the
        linear inequality r*Omega*(1 - sb*hx) - v - sb*vN <= 0,
        sb = (1 - margin)*sM/hx (sxN <= sb for Omega >= 0), with no bound
        at all in the window (the wheel may spin up freely there).
    rolling_start : bool
        The wheel starts rolling freely, sigma(0) = 0 (r*Omega = v at t = 0)
        whatever the start speed, which may be free (an entry speed).  Only
        with ``variable``, and not with a fixed start of the wheel.
    locked_speed : float, str, casadi.Function or None
        A lower bound of sigma: the slip of a wheel locked at this speed
        [m/s], sigma >= -locked_speed/vN (None: none but ``forward``'s
        rows).  A bound that keeps IPOPT's steps within the slips a locked
        wheel reaches (the lane change: 2 v_ref).  Only with ``variable``.
    """

    wheel: str = "Omega"
    speed: str | ca.Function = "v"
    radius: object = "r"
    vN: object = "vN"
    hx: object = 1.0
    peak_slip: object = "sxM"
    onset: object = 0.0
    margin: float | None = 0.01
    sigma_max: float = SIGMA_MAX
    forward: bool = True
    variable: bool = True
    rolling_start: bool = False
    locked_speed: object = None

    def __post_init__(self) -> None:
        if isinstance(self.speed, ca.Function):
            if self.speed.n_in() != 2 or self.speed.n_out() < 1 or self.speed.numel_out(0) != 1:
                rule = "must be a state's name or a casadi.Function (x, p) -> v (scalar)"
                raise ParameterError("slip.speed", self.speed.name(), rule)
        elif not isinstance(self.speed, str):
            rule = "must be a state's name or a casadi.Function (x, p) -> v (scalar)"
            raise ParameterError("slip.speed", self.speed, rule)
        if not isinstance(self.wheel, str):
            raise ParameterError("slip.wheel", self.wheel, "must be a state's name")
        check_quantity("slip.onset", self.onset)
        if is_number(self.onset):
            require_nonnegative("slip.onset", self.onset)
        for name in ("radius", "vN", "hx", "peak_slip"):
            check_quantity(f"slip.{name}", getattr(self, name))
        if self.margin is not None and not 0 <= self.margin < 1:
            raise ParameterError("slip.margin", self.margin, "must be in [0, 1) or None")
        if not 0 < self.sigma_max < 1:
            raise ParameterError("slip.sigma_max", self.sigma_max, "must be in (0, 1)")
        if self.locked_speed is not None:
            check_quantity("slip.locked_speed", self.locked_speed)
            if is_number(self.locked_speed):
                require_positive("slip.locked_speed", self.locked_speed)
            if not self.variable:
                rule = "needs variable=True (it bounds the slip variable sigma)"
                raise ParameterError("slip.locked_speed", self.locked_speed, rule)
        if self.rolling_start and not self.variable:
            rule = "needs variable=True (the start's sigma is the NLP's wheel state)"
            raise ParameterError("slip.rolling_start", True, rule)

    @property
    def follows(self) -> bool:
        """Whether the slip variable's scale sM/hx follows the parameters."""
        return not (is_number(self.hx) and is_number(self.peak_slip))

    def values(self, parameters: tuple[str, ...], p) -> dict:
        """r, vN, hx, sM at p (numbers or expressions alike)."""
        names = ("r", "vN", "hx", "sM")
        items = (self.radius, self.vN, self.hx, self.peak_slip)
        return {n: quantity(q, parameters, p) for n, q in zip(names, items, strict=True)}

    @property
    def speed_state(self) -> bool:
        """Whether v is a state (``speed`` a name) rather than a Function of x and p."""
        return isinstance(self.speed, str)


def speed_value(slip: SlipVariable, names: tuple[str, ...], x, p):
    """v of ``slip`` from the model's states x (a column, or one column per point; any
    wheel rows: v does not depend on them) and the parameters p, numbers or expressions
    alike."""
    if slip.speed_state:
        return x[names.index(slip.speed)]
    return slip.speed.map(x.shape[1])(x, p)


def speed_rate(slip: SlipVariable, names: tuple[str, ...], x, xdot, p):
    """dv/dt of ``slip`` from x, dx/dt and p (the chain rule on a Function's v)."""
    if slip.speed_state:
        return xdot[names.index(slip.speed)]
    xs = ca.SX.sym("x", slip.speed.numel_in(0))
    xd = ca.SX.sym("xdot", xs.numel())
    ps = ca.SX.sym("p", slip.speed.numel_in(1))
    rate = ca.jtimes(slip.speed(xs, ps), xs, xd)
    return ca.Function("speed_rate", [xs, xd, ps], [rate])(x, xdot, p)


def speed_states(slip: SlipVariable, names: tuple[str, ...], n_parameters: int) -> list[int]:
    """Indices of the states v depends on: the speed's own state where it is a name, else
    those the Function's value depends on."""
    if slip.speed_state:
        return [names.index(slip.speed)]
    xs, ps = ca.SX.sym("x", len(names)), ca.SX.sym("p", n_parameters)
    v = slip.speed(xs, ps)
    return [i for i in range(len(names)) if ca.depends_on(v, xs[i])]

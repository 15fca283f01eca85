"""Direct collocation of the braking OCP: Radau IIA on a mesh in normalized time.

Why Radau IIA (degree 3)
------------------------
The quarter car with the dynamic tire is stiff: the wheel spinning against
the tire's longitudinal spring has a mode near sqrt(cx*r^2/Theta) ~ 116 rad/s,
while the whole stop lasts seconds.  Explicit RK4 multiple shooting of this
model failed (measured in ``benchmarks/bench_ocp.py``).  Radau IIA
is L-stable (the fast mode is damped, not resolved, at h*lambda >> 1),
stiffly accurate (the last collocation point is the end of the interval, so
the end state is a collocation state and no separate continuity variable or
constraint is needed: the terminal conditions and the path constraints never
sit twice on one node, which keeps LICQ) and of order 2d - 1 = 5 at the mesh
points; it is the scheme of the usual stiff OCP codes (GPOPS-II, rockit's
``DirectCollocation``).  Degree 3 is the usual compromise: fewer points per
interval lose order, more make each interval denser without helping near
the non-smooth points of the optimal control (brake onset, wheel lock).

Time and mesh
-------------
t = tf*tau with tau in [0, 1] and tf free (in units of the point-mass
stopping time).  Each interval k carries its own copy T_k of tf, chained by
the equalities T_{k+1} = T_k: a single tf variable would enter every
interval's residuals, a dense column of the constraint Jacobian and a dense
row and column of the KKT matrix, and MUMPS's factorization would grow
faster than N (measured before: t(400)/t(100) = 5.2 to 8).  With the copies
every column of the Jacobian has at most ns*d + 2 entries and the KKT
matrix is banded.  The N intervals of the mesh in tau have
widths proportional to 1/(1 + g0*exp(-tau/0.02) + g1*exp(-(1 - tau)/0.01))
(:func:`mesh`; g0 = g1 = 0 is uniform): the brake onset, where the tire force
builds up (the first ~2 % of the stop), gets intervals up to 1 + g0 times
smaller, and the stop, where the wheel locks in the last ~1 % as the slip
variable falls to zero with v, up to 1 + g1 times smaller.  The control (TB,
or dTB/dt with a rate limit) is constant on each interval.

Variables, constraints
----------------------
States and control are scaled (:mod:`.scaling`), the wheel state is the
slip variable sigma (:mod:`ocp.core.slip`).  w = (tf_s, sigma0_s, xe0_s, Z, U,
T_1..T_{N-1}).  Constraints: the Radau residuals (divided by the interval
width, so O(1)), the chain of the T_k, the free-rolling start
(:func:`.problem.free_rolling_residual`) and the forward-turning wheel
v + sigma*vN >= 0 (Omega >= 0) at every collocation point but the last,
where v = sigma = 0 are bounds.  Objective: x(tf)/x_ref plus
``control_penalty`` * sum((u[k+1] - u[k])^2).

The slip bound
--------------
The cubic characteristic is only C1 at sM and the optimal slip of a long
stop sits exactly there: IPOPT cycles across the kink.  The slip variable
is therefore bounded to |sigma| <= (1 - slip_margin)*sxM/hx (on a friction
profile that exceeds the tire's mu, at its largest factor's peak:
:func:`slip_peak_factor`) at the collocation points where ``free`` is False
(:meth:`.solve.BrakingSolver.slip_free`): free are the points of the
onset window (the optimum briefly overshoots the slip, or locks the wheel,
to build the tire force faster), and every point of a stop shorter than
one relaxation length FxM/(sxM*cx) of the tire (0.18 m for the paper's
tire, e.g. 1 m/s): there the force lags the slip all the way, the optimal
slip lies well beyond sxM, off the kink, and the bound would exclude it
(measured at 1 m/s on -20 ... 10 degrees: 0.3 % to 3 % shorter without it,
and shorter than the locked wheel's, in 46 to 59 iterations).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from tmeasy_sym.params.parameters import TireParameters

from ...core.slip import SIGMA_MAX
from ...core.structured import BlockNlp, Layout
from ...core.transcription import mesh, radau_interval
from .problem import free_rolling_residual
from .scaling import (
    nlp_parameter_layout,
    parameter_count,
    physical_state,
    scaled_rhs,
    scales,
    split_parameters,
)


def interval_function(
    tire: TireParameters, rate_limited: bool, degree: int, friction=None
) -> ca.Function:
    """Radau residuals of one interval of the quarter car (:func:`.radau_interval`)."""
    return radau_interval(scaled_rhs(tire, rate_limited, friction), degree)


def start_state(rate_limited: bool, start):
    """Scaled start state (0, 1, sigma0_s, xe0_s[, 0]) from the two free values."""
    z0 = ca.vertcat(0.0, 1.0, start[0], start[1])
    return ca.vertcat(z0, 0.0) if rate_limited else z0


def build_nlp(
    tire: TireParameters,
    rate_limited: bool,
    nodes: int,
    degree: int,
    grading: tuple[float, float],
    control_penalty: float,
    friction=None,
) -> tuple[dict, Layout, int]:
    """The NLP ``{x, p, f, g}`` (MX), its layout and its number of equalities.

    g = (Radau residuals, T_{k+1} - T_k, free-rolling residuals | wheel turns
    forward): the first ``n_eq`` entries are equalities, the rest ``>= 0``.
    ``friction``: the road's friction profile (None: uniform ``mu``).
    """
    parts, layout, n_eq = build_parts(
        tire, rate_limited, nodes, degree, grading, control_penalty, friction
    )
    return parts.nlp(), layout, n_eq


def build_parts(
    tire: TireParameters,
    rate_limited: bool,
    nodes: int,
    degree: int,
    grading: tuple[float, float],
    control_penalty: float,
    friction=None,
) -> tuple[BlockNlp, Layout, int]:
    """:func:`build_nlp`'s NLP as N interval blocks and the rest (:mod:`ocp.core.structured`)."""
    ns = 5 if rate_limited else 4
    layout = Layout(nodes, degree, ns)
    w, P = ca.MX.sym("w", layout.size), ca.MX.sym("P", parameter_count(tire))
    _, start, Z, U = layout.split(w)
    T = layout.interval_times(w)
    z0 = start_state(rate_limited, start)
    ends = Z[:, degree - 1 :: degree]
    zs = ca.horzcat(z0, ends[:, : nodes - 1])
    dtau = ca.DM(np.diff(mesh(nodes, grading))).T
    block = interval_function(tire, rate_limited, degree, friction)
    chain = T[0, 1:] - T[0, :-1]
    sc = scales(tire, P)
    pt, pc = split_parameters(tire, P)
    alpha = nlp_parameter_layout(tire).unpack(P)["alpha"]
    rolling = free_rolling_residual(tire, friction)(physical_state(z0, sc), alpha, pt, pc)
    forward = Z[1, :-1] + Z[2, :-1] * (sc["sigma"] * sc["vN"] / sc["v"])
    f = ends[0, nodes - 1] + control_penalty * ca.sumsqr(ca.diff(U, 1, 1))
    rest = ca.vertcat(chain.T, rolling, forward.T)
    parts = BlockNlp(w=w, p=P, f=f, block=block, args=(zs, Z, U, T, dtau, P), rest=rest,
                     nodes=nodes, label="the quarter-car interval block")  # fmt: skip
    n_res = ns * degree * nodes
    return parts, layout, n_res + nodes - 1 + 2


def bound_terms(sc: dict) -> dict:
    """The bound values that move with the parameters, from the scales ``sc``.

    ``sigma_lock``: the scaled slip variable of a wheel locked at 2 v0 (its
    magnitude); ``sigma_max``: SIGMA_MAX/hx scaled.  Numbers or CasADi
    expressions alike.
    """
    return {
        "sigma_lock": 2.0 * sc["v"] / (sc["vN"] * sc["sigma"]),
        "sigma_max": SIGMA_MAX / (sc["hx"] * sc["sigma"]),
    }


@dataclass(frozen=True, slots=True)
class BoundParts:
    """Bounds as ``base + sum(coefficient[term] * value[term])``, affine in :func:`bound_terms`.

    ``base[key]`` and ``coefficients[term][key]`` are arrays for the keys
    lbx, ubx, lbg, ubg.
    """

    base: dict
    coefficients: dict

    def at(self, values: dict) -> dict:
        """Numeric bounds for the term values ``values`` (numbers)."""
        out = {k: v.copy() for k, v in self.base.items()}
        for term, coefficient in self.coefficients.items():
            for key, c in coefficient.items():
                out[key] = out[key] + c * float(values[term])
        return out

    def function(self, scales_function: ca.Function) -> ca.Function:
        """``P -> (lbx, ubx, lbg, ubg)`` as a CasADi Function (finite parts only).

        Infinite bounds (``ubg`` of the inequalities) are returned as 0
        there: they do not move with P.
        """
        P = ca.SX.sym("P", scales_function.size1_in(0))
        terms = bound_terms(scales_function(P=P))
        out = []
        for key in ("lbx", "ubx", "lbg", "ubg"):
            base = np.where(np.isfinite(self.base[key]), self.base[key], 0.0)
            expr = ca.DM(base)
            for term, coefficient in self.coefficients.items():
                if key in coefficient:
                    expr = expr + ca.DM(coefficient[key]) * terms[term]
            out.append(expr)
        return ca.Function("bounds", [P], out, ["P"], ["lbx", "ubx", "lbg", "ubg"])


def slip_peak_factor(friction) -> float:
    """The slip bound's factor on the road ``friction`` (a friction profile, None: uniform).

    The slips of the characteristic scale with the road's friction (sxM with
    mu/mu0), and the slip scale sxM/hx is the tire's on its own ``mu``: on a
    profile whose factor exceeds 1 somewhere, a bound at that scale would hold
    the slip below the peak there (on the hmmwv tire, mu = 0.8, across a jump
    to 1.0 the optimum was 1.3 % longer than a closed loop that did not know
    the road).  So the bound is at the largest factor's peak, at least the
    tire's own: where the factor is smaller the optimal slip lies below the
    bound, at its own peak, as on a jump down from the tire's own friction.
    """
    return 1.0 if friction is None else max(1.0, *friction.factors)


def bound_parts(
    layout: Layout,
    rate_limited: bool,
    n_eq: int,
    n_g: int,
    slip_margin: float | None,
    free,
    peak_factor: float = 1.0,
) -> BoundParts:
    """Bounds of the scaled variables and constraints (see :func:`bounds`); the slip
    bound is ``peak_factor`` times (1 - slip_margin)*sxM/hx (:func:`slip_peak_factor`)."""
    ns, nz = layout.states, layout.degree * layout.nodes
    lo = np.repeat(np.array([-0.1, 0.0, 0.0, -3.0, -1.0][:ns])[:, None], nz, axis=1)
    hi = np.repeat(np.array([10.0, 2.0, 0.0, 3.0, 0.0][:ns])[:, None], nz, axis=1)
    c_lock, c_max = np.zeros_like(lo), np.zeros_like(hi)
    c_lock[2], c_max[2] = -1.0, 1.0
    if slip_margin is not None:
        bounded = ~np.asarray(free, dtype=bool)
        limit = (1.0 - slip_margin) * peak_factor
        lo[2, bounded], hi[2, bounded] = -limit, limit
        c_lock[2, bounded] = c_max[2, bounded] = 0.0
    lo[1:3, -1] = hi[1:3, -1] = c_lock[2, -1] = c_max[2, -1] = 0.0
    u_lo, u_hi = (-1.0, 1.0) if rate_limited else (-1.0, 0.0)
    nodes = layout.nodes

    def vector(tf, start, Z, u):
        return layout.join(tf, start, Z, np.full(nodes, u))

    zero = np.zeros(2)
    base = {
        "lbx": vector(np.r_[0.5, np.full(nodes - 1, -np.inf)], (-1.0, -3.0), lo, u_lo),
        "ubx": vector(np.r_[20.0, np.full(nodes - 1, np.inf)], (1.0, 3.0), hi, u_hi),
        "lbg": np.zeros(n_g),
        "ubg": np.concatenate([np.zeros(n_eq), np.full(n_g - n_eq, np.inf)]),
    }
    coefficients = {
        "sigma_lock": {"lbx": vector(0.0, zero, c_lock, 0.0)},
        "sigma_max": {"ubx": vector(0.0, zero, c_max, 0.0)},
    }
    return BoundParts(base, coefficients)


def bounds(
    layout: Layout,
    rate_limited: bool,
    n_eq: int,
    n_g: int,
    sc: dict,
    slip_margin: float | None,
    free,
    peak_factor: float = 1.0,
) -> dict:
    """Bounds of the scaled variables and constraints at the numeric scales ``sc``.

    On the way: v in [0, 2 v0]; sigma in [-2 v0/vN, SIGMA_MAX/hx] (the wheel
    may lock at any speed), or +-(1 - slip_margin)*peak_factor*sxM/hx at the
    collocation points where ``free`` (bool, d*N) is False; |xe| <= 3 FxM/cx; TB in
    [-TBmax, 0]; x in [-0.1, 10] point-mass distances; tf = T_0 in
    [0.5, 20] t_ref (the other T_k are tied to it, unbounded: N barrier
    terms on copies of one value would weigh its bound N times).  At tf:
    v = sigma = 0.
    """
    parts = bound_parts(layout, rate_limited, n_eq, n_g, slip_margin, free, peak_factor)
    return parts.at(bound_terms(sc))

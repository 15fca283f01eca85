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
t = tf*tau with tau in [0, 1] and tf free (a decision variable in units of
the point-mass stopping time).  The N intervals of the mesh in tau have
widths proportional to 1/(1 + g0*exp(-tau/0.02) + g1*exp(-(1 - tau)/0.01))
(:func:`mesh`; g0 = g1 = 0 is uniform): the brake onset, where the tire force
builds up (the first ~2 % of the stop), gets intervals up to 1 + g0 times
smaller, and the stop, where the wheel locks in the last ~1 % as the slip
variable falls to zero with v, up to 1 + g1 times smaller.  The control (TB,
or dTB/dt with a rate limit) is constant on each interval.

Variables, constraints
----------------------
States and control are scaled (:mod:`ocp.scaling`), the wheel state is the
slip variable sigma (:mod:`ocp.states`).  w = (tf_s, sigma0_s, xe0_s, Z, U).
Constraints: the Radau residuals (divided by the interval width, so O(1)),
the free-rolling start (:func:`ocp.problem.free_rolling_residual`) and the
forward-turning wheel v + sigma*vN >= 0 (Omega >= 0) at every collocation
point but the last, where v = sigma = 0 are bounds.  The slip variable is
bounded to |sigma| <= (1 - slip_margin)*sxM/hx at the collocation points
after the brake onset (t > onset_window on the guess's time scale; see
:class:`ocp.problem.BrakingProblem`): in the onset window it is free, since
the optimum briefly overshoots the slip there (or locks the wheel at low
speed) to build the tire force faster.  Objective: x(tf)/x_ref plus
``control_penalty`` * sum((u[k+1] - u[k])^2).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from tmeasy_sym.params.parameters import TireParameters

from .problem import free_rolling_residual
from .scaling import parameter_count, physical_state, scaled_rhs, scales, split_parameters
from .states import SIGMA_MAX

#: Widths of the mesh refinement at the brake onset and at the stop, in normalized time.
ONSET_WIDTH, STOP_WIDTH = 0.02, 0.01


def mesh(nodes: int, grading: tuple[float, float]) -> np.ndarray:
    """Mesh points 0 = tau_0 < ... < tau_N = 1 in normalized time.

    Interval widths are proportional to
    1/(1 + g0*exp(-tau/ONSET_WIDTH) + g1*exp(-(1 - tau)/STOP_WIDTH)) at the
    interval's midpoint tau, with ``grading = (g0, g1)``.
    """
    g0, g1 = grading
    u = (np.arange(nodes) + 0.5) / nodes
    for _ in range(5):  # widths evaluated at the (refined) interval midpoints
        w = 1.0 / (1.0 + g0 * np.exp(-u / ONSET_WIDTH) + g1 * np.exp(-(1 - u) / STOP_WIDTH))
        tau = np.concatenate([[0.0], np.cumsum(w) / np.sum(w)])
        u = 0.5 * (tau[1:] + tau[:-1])
    return tau


def collocation_times(layout: Layout, grading: tuple[float, float]) -> np.ndarray:
    """Normalized times tau of the collocation points, interval by interval."""
    tau = mesh(layout.nodes, grading)
    c = np.array(ca.collocation_points(layout.degree, "radau"))
    return (tau[:-1, None] + np.diff(tau)[:, None] * c[None, :]).ravel()


@dataclass(frozen=True, slots=True)
class Layout:
    """Where the variables sit in the NLP's decision vector w.

    w = (tf_s, sigma0_s, xe0_s, Z, U): ``Z`` the scaled states at the d
    collocation points of each of the N intervals (ns x d*N, column-major),
    ``U`` the N scaled controls.
    """

    nodes: int
    degree: int
    states: int

    @property
    def size(self) -> int:
        """Number of decision variables."""
        return 3 + self.states * self.degree * self.nodes + self.nodes

    def split(self, w):
        """(tf_s, start, Z as ns x (d*N), U as 1 x N) of a vector ``w``."""
        nz = self.states * self.degree * self.nodes
        Z = ca.reshape(w[3 : 3 + nz], self.states, self.degree * self.nodes)
        return w[0], w[1:3], Z, ca.reshape(w[3 + nz :], 1, self.nodes)

    def join(self, tf_s, start, Z, U) -> np.ndarray:
        """Inverse of :meth:`split` for numbers."""
        return np.concatenate([[tf_s], np.ravel(start), np.ravel(Z, order="F"), np.ravel(U)])


def interval_function(tire: TireParameters, rate_limited: bool, degree: int) -> ca.Function:
    """Radau residuals of one interval: ``(zs, Z, u, tf_s, dtau, P) -> res`` (ns x d).

    ``zs`` the scaled state at the interval's start, ``Z`` at its collocation
    points; ``res = (Lagrange derivative)/dtau - tf_s * f_s(Z, u, P)`` = 0.
    """
    rhs = scaled_rhs(tire, rate_limited)
    ns = rhs.size1_in(0)
    C, _, _ = ca.collocation_coeff(ca.collocation_points(degree, "radau"))
    zs, Z = ca.SX.sym("zs", ns), ca.SX.sym("Z", ns, degree)
    u, tf_s, dtau = ca.SX.sym("u"), ca.SX.sym("tf_s"), ca.SX.sym("dtau")
    P = ca.SX.sym("P", rhs.size1_in(2))
    slopes = ca.horzcat(zs, Z) @ ca.DM(C)
    res = slopes / dtau - tf_s * rhs.map(degree)(Z, u, P)
    return ca.Function(
        "radau_interval",
        [zs, Z, u, tf_s, dtau, P],
        [res],
        ["zs", "Z", "u", "tf_s", "dtau", "P"],
        ["res"],
    )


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
) -> tuple[dict, Layout, int]:
    """The NLP ``{x, p, f, g}`` (MX), its layout and its number of equalities.

    g = (Radau residuals, free-rolling residuals | wheel turns forward): the
    first ``n_eq`` entries are equalities, the rest ``>= 0``.
    """
    ns = 5 if rate_limited else 4
    layout = Layout(nodes, degree, ns)
    w, P = ca.MX.sym("w", layout.size), ca.MX.sym("P", parameter_count(tire))
    tf_s, start, Z, U = layout.split(w)
    z0 = start_state(rate_limited, start)
    ends = Z[:, degree - 1 :: degree]
    zs = ca.horzcat(z0, ends[:, : nodes - 1])
    dtau = ca.DM(np.diff(mesh(nodes, grading))).T
    res = interval_function(tire, rate_limited, degree).map(nodes)(zs, Z, U, tf_s, dtau, P)
    sc = scales(tire, P)
    pt, pc = split_parameters(tire, P)
    rolling = free_rolling_residual(tire)(physical_state(z0, sc), P[1], pt, pc)
    forward = Z[1, :-1] + Z[2, :-1] * (sc["sigma"] * sc["vN"] / sc["v"])
    f = ends[0, nodes - 1] + control_penalty * ca.sumsqr(ca.diff(U, 1, 1))
    g = ca.vertcat(ca.vec(res), rolling, forward.T)
    return {"x": w, "p": P, "f": f, "g": g}, layout, res.numel() + 2


def bounds(
    layout: Layout,
    rate_limited: bool,
    n_eq: int,
    n_g: int,
    sc: dict,
    slip_margin: float | None,
    free,
) -> dict:
    """Bounds of the scaled variables and constraints at the numeric scales ``sc``.

    On the way: v in [0, 2 v0]; sigma in [-2 v0/vN, SIGMA_MAX/hx] (the wheel
    may lock at any speed), or +-(1 - slip_margin)*sxM/hx at the collocation
    points where ``free`` (bool, d*N) is False; |xe| <= 3 FxM/cx; TB in
    [-TBmax, 0]; x in [-0.1, 10] point-mass distances; tf in [0.5, 20] t_ref.
    At tf: v = sigma = 0.
    """
    ns, nz = layout.states, layout.degree * layout.nodes
    lo = np.array([-0.1, 0.0, -2.0 * sc["v"] / sc["vN"] / sc["sigma"], -3.0, -1.0][:ns])
    hi = np.array([10.0, 2.0, SIGMA_MAX / sc["hx"] / sc["sigma"], 3.0, 0.0][:ns])
    lo, hi = np.repeat(lo[:, None], nz, axis=1), np.repeat(hi[:, None], nz, axis=1)
    if slip_margin is not None:
        bounded = ~np.asarray(free, dtype=bool)
        lo[2, bounded], hi[2, bounded] = -(1.0 - slip_margin), 1.0 - slip_margin
    lo[1:3, -1] = hi[1:3, -1] = 0.0
    u_lo, u_hi = (-1.0, 1.0) if rate_limited else (-1.0, 0.0)
    lbx = layout.join(0.5, (-1.0, -3.0), lo, np.full(layout.nodes, u_lo))
    ubx = layout.join(20.0, (1.0, 3.0), hi, np.full(layout.nodes, u_hi))
    lbg = np.zeros(n_g)
    ubg = np.concatenate([np.zeros(n_eq), np.full(n_g - n_eq, np.inf)])
    return {"lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}

"""The per-sample work as one CasADi Function: estimator, shift, QP, new control.

``nmpc_step(y, capacity_prev, z, P, u_prev, par) -> (capacity, z_new, P_new, u_new, slack,
accepted, gap)``:

1. the EKF (:func:`ocp.control.formulation.estimator_function`) from the
   last estimate ``z``, ``P`` with the capacity applied over the last
   sample and the measured state ``y``;
2. the shift ubar = S @ u_prev (:func:`~ocp.control.formulation.shift_matrix`), or
   the released brake where the wheel is locked while the car slides
   (:func:`held_linearization`);
3. the condensed Gauss-Newton QP at (z_new, ubar), solved by the fixed-step
   interior-point method of :mod:`ocp.control.qp` (``gap`` its final mean
   complementarity);
   (its iterate clipped to the bounds, the slack raised to what the rows need;
   only a non-finite step is refused: du = 0);
4. u_new = clip(ubar + du, U_MIN, 1) and the capacity u_new[0]*TBmax [N m] to hold
   over the next sample.

One SX Function, generated as one straight C function (:mod:`ocp.control.kernel`).
"""

from __future__ import annotations

import casadi as ca

from tmeasy_sym.params.parameters import TireParameters

from .formulation import (
    U_MIN,
    Z_SIZE,
    Model,
    estimator_function,
    kernel_layout,
    qp_data_function,
    shift_matrix,
    slip_bound_terms,
)
from .options import EstimatorOptions, NmpcOptions
from .qp import solve_dense_qp

#: Relative margin of |TB| below the capacity at which the brake counts as holding.
HELD_EPS = 1e-3

STEP_INPUTS = ("y", "capacity_prev", "z", "P", "u_prev", "par")
STEP_OUTPUTS = ("capacity", "z_new", "P_new", "u_new", "slack", "accepted", "gap")


def held_linearization(tire, nmpc, z, ubar, par):
    """ubar, or the released brake where the wheel is locked while the car slides.

    While the brake holds the wheel (|TB| < the capacity: stiction), the model does not
    depend on the capacity above |TB|, so a linearization there sees no way out of a
    lock.  Where the held wheel's slip breaks the slip bound while the bound is not
    widened (the remaining stop longer than the tire's relaxation length), the RTI is
    linearized at the released brake instead, u_k = U_MIN: the plan along which the
    wheel spins back up, so that the QP sees what a release does.  Linearized just
    below the held torque (tried first), the predicted wheel came back too slowly
    within the horizon for the QP to prefer the release: the hmmwv tire with noise 0.02
    on mu = 0.3 (``--seed 2``) stayed locked for 2.4 s (1.092 times the optimum), and
    0.11 s (1.019) released.  A wheel held within the bound (the car at rest) or at the
    end of a stop (the bound widened, where locking may be optimal) keeps its plan.
    """
    m = Model(tire, par)
    TBmax = m.scenario["TBmax"]
    out = m.car_function(
        z[:4], 0.0, ubar[0] * TBmax, m.scenario["alpha"], m.tire_with(z[4]), m.p_car
    )
    used = ca.fabs(out[2]) / TBmax
    sM, _, widen = slip_bound_terms(m, z[:4], z[4])
    bound = -(1 - nmpc.slip_margin) * sM * (1 + widen)
    # the bound not yet widened (the remaining stop longer than the tire's relaxation
    # length): where it is, a locked wheel may be the optimum's and keeps its plan
    sliding = ca.logic_and(out[3] < bound, widen < 1)
    locked = ca.logic_and(used < ubar[0] * (1 - HELD_EPS), sliding)
    return ca.if_else(locked, ca.DM.ones(ubar.shape) * U_MIN, ubar)


def step_function(
    tire: TireParameters, nmpc: NmpcOptions, estimator: EstimatorOptions
) -> ca.Function:
    """The per-sample Function (module docstring)."""
    N = nmpc.nodes
    ekf = estimator_function(tire, nmpc, estimator)
    data = qp_data_function(tire, nmpc)
    y, cap_prev = ca.SX.sym("y", 4), ca.SX.sym("capacity_prev")
    z, P = ca.SX.sym("z", Z_SIZE), ca.SX.sym("P", 25)
    u_prev = ca.SX.sym("u_prev", N)
    par = ca.SX.sym("par", kernel_layout(tire).size)
    z_new, P_new = ekf(y, cap_prev, z, P, par)
    ubar = ca.mtimes(ca.DM(shift_matrix(nmpc)), u_prev)
    TBmax = kernel_layout(tire).unpack(par)["TBmax"]
    ubar = held_linearization(tire, nmpc, z_new, ubar, par)
    H, g, A, lba, lbx, ubx = data(z_new[:5], ubar, cap_prev / TBmax, par)
    du, gap = solve_dense_qp(H, g, A, lba, lbx, ubx)
    # The interior-point iterate after a fixed count may violate the rows a little (an
    # unconverged QP): the slack is raised to what the rows need, so the step is always a
    # feasible point of the QP (the soft bounds), and only a non-finite one is refused.
    du_u = ca.fmin(ca.fmax(du[:N], lbx[:N]), ubx[:N])
    need = ca.mmax(lba - ca.mtimes(A[:, :N], du_u))
    slack = ca.fmax(du[N], need)
    accepted = ca.logic_and(ca.mmax(ca.fabs(du_u)) < 10, ca.fabs(slack) < 1e12)
    du = ca.if_else(accepted, ca.vertcat(du_u, slack), ca.DM.zeros(N + 1))
    u_new = ca.fmin(ca.fmax(ubar + du[:N], U_MIN), 1.0)
    return ca.Function(
        "nmpc_step",
        [y, cap_prev, z, P, u_prev, par],
        [u_new[0] * TBmax, z_new, P_new, u_new, du[N], accepted, gap],
        STEP_INPUTS,
        STEP_OUTPUTS,
        {"cse": True},
    )

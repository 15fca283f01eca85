"""The per-sample work as one CasADi Function: estimator, shift, QP, new control.

``nmpc_step(y, capacity_prev, z, P, u_prev, par) -> (capacity, z_new, P_new, u_new, slack,
accepted, gap)``:

1. the EKF (:func:`ocp.control.formulation.estimator_function`) from the
   last estimate ``z``, ``P`` with the capacity applied over the last
   sample and the measured state ``y``;
2. the shift ubar = S @ u_prev (:func:`~ocp.control.formulation.shift_matrix`);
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
    estimator_function,
    kernel_layout,
    qp_data_function,
    shift_matrix,
)
from .options import EstimatorOptions, NmpcOptions
from .qp import solve_dense_qp

STEP_INPUTS = ("y", "capacity_prev", "z", "P", "u_prev", "par")
STEP_OUTPUTS = ("capacity", "z_new", "P_new", "u_new", "slack", "accepted", "gap")


def step_function(
    tire: TireParameters, nmpc: NmpcOptions, estimator: EstimatorOptions
) -> ca.Function:
    """The per-sample Function (module docstring)."""
    N = nmpc.nodes
    ekf = estimator_function(tire, nmpc, estimator)
    data = qp_data_function(tire, nmpc)
    y, cap_prev = ca.SX.sym("y", 4), ca.SX.sym("capacity_prev")
    z, P = ca.SX.sym("z", 5), ca.SX.sym("P", 25)
    u_prev = ca.SX.sym("u_prev", N)
    par = ca.SX.sym("par", kernel_layout(tire).size)
    z_new, P_new = ekf(y, cap_prev, z, P, par)
    ubar = ca.mtimes(ca.DM(shift_matrix(nmpc)), u_prev)
    TBmax = kernel_layout(tire).unpack(par)["TBmax"]
    H, g, A, lba, lbx, ubx = data(z_new, ubar, cap_prev / TBmax, par)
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

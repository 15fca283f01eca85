"""The per-sample work as one CasADi Function: estimator, shift, QP, new control.

``nmpc_step(y, capacity_prev, z, P, u_prev, par) -> (capacity, z_new, P_new, u_new, slack,
accepted)``:

1. the EKF (:func:`ocp.control.formulation.estimator_function`) from the
   last estimate ``z``, ``P`` with the capacity applied over the last
   sample and the measured state ``y``;
2. the shift ubar = S @ u_prev (:func:`~ocp.control.formulation.shift_matrix`);
3. the condensed Gauss-Newton QP at (z_new, ubar), solved by ``qrqp``;
   (a step that violates the rows or bounds is refused: du = 0);
4. u_new = clip(ubar + du, U_MIN, 1) and the capacity u_new[0]*TBmax [N m] to hold
   over the next sample.

An MX Function around SX pieces and the QP solver, so that CasADi generates
it as one C function (:mod:`ocp.control.kernel`).
"""

from __future__ import annotations

import casadi as ca

from tmeasy_sym.params.parameters import TireParameters

from .formulation import (
    SLACK_MAX,
    U_MIN,
    estimator_function,
    kernel_layout,
    qp_data_function,
    shift_matrix,
)
from .options import EstimatorOptions, NmpcOptions

STEP_INPUTS = ("y", "capacity_prev", "z", "P", "u_prev", "par")
STEP_OUTPUTS = ("capacity", "z_new", "P_new", "u_new", "slack", "accepted")
#: Iteration limit of the QP (the condensed QP has 2N + 1 rows and N + 1 variables).
QP_MAX_ITER = 100
#: Largest violation of the QP's rows and bounds (scaled) of a step that is taken.
FEASIBILITY_TOL = 1e-6


def qp_solver(nmpc: NmpcOptions) -> ca.Function:
    """qrqp on the dense condensed QP of N + 1 variables and 2N rows."""
    n = nmpc.nodes + 1
    H = ca.Sparsity.dense(n, n)
    A = ca.Sparsity.dense(2 * nmpc.nodes, n)
    opts = {
        "print_iter": False,
        "print_header": False,
        "print_info": False,
        "error_on_fail": False,
        "max_iter": QP_MAX_ITER,
    }
    return ca.conic("nmpc_qp", "qrqp", {"h": H, "a": A}, opts)


def step_function(
    tire: TireParameters, nmpc: NmpcOptions, estimator: EstimatorOptions
) -> ca.Function:
    """The per-sample Function (module docstring)."""
    N = nmpc.nodes
    ekf = estimator_function(tire, nmpc, estimator)
    data = qp_data_function(tire, nmpc)
    qp = qp_solver(nmpc)
    y, cap_prev = ca.MX.sym("y", 4), ca.MX.sym("capacity_prev")
    z, P = ca.MX.sym("z", 5), ca.MX.sym("P", 25)
    u_prev = ca.MX.sym("u_prev", N)
    par = ca.MX.sym("par", kernel_layout(tire).size)
    z_new, P_new = ekf(y, cap_prev, z, P, par)
    ubar = ca.mtimes(ca.DM(shift_matrix(nmpc)), u_prev)
    H, g, A, lba, lbx, ubx = data(z_new, ubar, par)
    sol = qp(h=H, g=g, a=A, lba=lba, uba=ca.inf, lbx=lbx, ubx=ubx)
    # qrqp can stop at an infeasible point and still say success: such a step is refused
    # (du = 0, the shifted previous solution is applied).
    du = sol["x"]
    row = ca.mtimes(A, du) - lba
    feasible = ca.logic_and(ca.mmin(row) > -FEASIBILITY_TOL, ca.mmin(du - lbx) > -FEASIBILITY_TOL)
    accepted = ca.logic_and(feasible, ca.mmax(ca.fabs(du)) < 10 * SLACK_MAX)  # and not NaN
    du = ca.if_else(accepted, du, ca.DM.zeros(N + 1))
    u_new = ca.fmin(ca.fmax(ubar + du[:N], U_MIN), 1.0)
    TBmax = kernel_layout(tire).unpack(par)["TBmax"]
    return ca.Function(
        "nmpc_step",
        [y, cap_prev, z, P, u_prev, par],
        [u_new[0] * TBmax, z_new, P_new, u_new, du[N], accepted],
        STEP_INPUTS,
        STEP_OUTPUTS,
    )

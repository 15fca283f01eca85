"""A dense convex QP solved by a fixed number of primal-dual interior-point steps, in SX.

    minimize 0.5*x'Hx + g'x  subject to  A x >= b,  lower <= x <= upper

Mehrotra's predictor-corrector from x = 0 with slacks max(residual, 1) and
multipliers 1/slack (a centred start: inactive rows far from their bound,
such as the widened slip bound at the end of a stop, start with small
multipliers), :data:`ITERATIONS` steps, each with the fraction-to-the-boundary
rule at :data:`TAU`, frozen once converged (:data:`MU_STOP`); the bounds
are kept apart from the rows, so the Newton
matrix is H + A' W A + W_lower + W_upper, positive definite (every weight
w > 0), factored once per step by Cholesky for the predictor's and the
corrector's solves (CasADi's generic ``solve``, a QR factorization, made the
per-sample Function 118,705 SX instructions at the defaults; the factor
92,649, and the generated C step 15 % faster).  A fixed count and no branches:
the solver is a plain SX expression of H, g, A, b and the bounds, with
their structural zeros (the condensed slip rows are lower triangular), so
the per-sample Function stays one SX graph that CasADi generates as
straight C, with the same work at every sample.

Why not CasADi's QP plugins: ``qrqp`` (active set, code-generatable) cycled
or returned infeasible points while reporting success on the condensed QPs
of this controller (degenerate, nearly parallel slip rows whenever the
linearization is far from the new solution: after a drop of the friction,
and near the end of a stop; measured: the loop stalled at 4 m/s on mu = 1),
``hpipm`` needs the stage-wise layout and refuses a dense constraint matrix
("(A_ + total).nnz() == total.nnz()" fails at init), and ``osqp`` sets up
and factorizes afresh in each call (about 1 ms per QP here).
"""

from __future__ import annotations

import casadi as ca

#: Interior-point steps per QP (measured on a degenerate QP of the controller, after a
#: friction drop: a mean complementarity of 4e-9 after 8 steps, 4e-17 after 12).
ITERATIONS = 8
#: Mean complementarity below which the iterate no longer moves (past it
#: the Newton systems divide by slacks near 0 and the steps lose all accuracy).
MU_STOP = 1e-9
#: Largest weight lam/s in the Newton matrix (its condition stays below ~1e16).
W_MAX = 1e12
#: Fraction to the boundary.
TAU = 0.99


def _step_length(v, dv):
    """Largest alpha in (0, 1] with v + alpha*dv >= (1 - TAU)*v (v > 0)."""
    ratios = ca.if_else(dv < 0, -TAU * v / ca.fmin(dv, -1e-300), 1.0)
    return ca.fmin(1.0, ca.mmin(ratios))


def solve_dense_qp(H, g, A, b, lower, upper, iterations: int = ITERATIONS):
    """(x, gap): the solution of the QP (module docstring) and the final mean s'lam [-].

    SX expressions: H (n x n, positive semidefinite), g, lower, upper (n), A (m x n), b (m).
    """
    n = H.shape[0]
    x = ca.SX.zeros(n, 1)
    # Blocks of the inequalities: (value of C x - d, C dx, C' y) for rows, lower, upper.
    blocks = (
        (lambda x: A @ x - b, lambda dx: A @ dx, lambda y: A.T @ y),
        (lambda x: x - lower, lambda dx: dx, lambda y: y),
        (lambda x: upper - x, lambda dx: -dx, lambda y: -y),
    )
    s = [ca.fmax(value(x), 1.0) for value, _, _ in blocks]
    lam = [1.0 / si for si in s]  # centred: s*lam = 1
    count = sum(si.shape[0] for si in s)
    for _ in range(iterations):
        r_dual = (
            H @ x
            + g
            - sum((adj(li) for (_, _, adj), li in zip(blocks, lam, strict=True)), ca.SX(n, 1))
        )
        r_prim = [value(x) - si for (value, _, _), si in zip(blocks, s, strict=True)]
        w = [ca.fmin(li / si, W_MAX) for li, si in zip(lam, s, strict=True)]
        M = H + A.T @ ca.diag(w[0]) @ A + ca.diag(w[1] + w[2])
        mu = sum(ca.dot(si, li) for si, li in zip(s, lam, strict=True)) / count
        R = ca.chol(M)  # M = R'R, positive definite (w > 0); one factor for both solves

        def direction(targets, R=R, w=w, r_dual=r_dual, r_prim=r_prim, s=s, lam=lam):
            rhs = -r_dual
            for (_, _, adj), t, si, li, wi, ri in zip(
                blocks, targets, s, lam, w, r_prim, strict=True
            ):
                rhs = rhs + adj((t - si * li) / si - wi * ri)
            dx = ca.solve(R, ca.solve(R.T, rhs))
            ds = [op(dx) + ri for (_, op, _), ri in zip(blocks, r_prim, strict=True)]
            dlam = [
                (t - si * li - li * di) / si
                for t, si, li, di in zip(targets, s, lam, ds, strict=True)
            ]
            return dx, ds, dlam

        def length(ds, dlam, s=s, lam=lam):
            parts = [_step_length(v, dv) for v, dv in zip(s + lam, ds + dlam, strict=True)]
            return ca.mmin(ca.vertcat(*parts))

        zero = [ca.SX.zeros(si.shape[0], 1) for si in s]
        dx, ds, dlam = direction(zero)
        a_aff = length(ds, dlam)
        gap_aff = sum(
            ca.dot(si + a_aff * di, li + a_aff * dl)
            for si, di, li, dl in zip(s, ds, lam, dlam, strict=True)
        )
        sigma = (gap_aff / count / mu) ** 3
        dx, ds, dlam = direction([sigma * mu - di * dl for di, dl in zip(ds, dlam, strict=True)])
        alpha = ca.if_else(mu < MU_STOP, 0.0, length(ds, dlam))  # converged: stay
        x = x + alpha * dx
        s = [si + alpha * di for si, di in zip(s, ds, strict=True)]
        lam = [li + alpha * dl for li, dl in zip(lam, dlam, strict=True)]
    return x, sum(ca.dot(si, li) for si, li in zip(s, lam, strict=True)) / count

"""Standard errors, correlations and identifiability of a fit (docs/model/fit.md).

From the Jacobian J of the weighted residuals with respect to the scaled
parameters z (each fitted value divided by its value at the optimum, so a
step delta is relative) at the optimum: the Gauss-Newton covariance
s^2 (J^T J)^-1 with the residual variance s^2 = r.r/(m - n), taken through
the singular value decomposition J = U S V^T.  Directions whose singular
value is below ``tol`` times the largest are not determined by the data:
the parameters that carry them (more than half of the parameter's unit
vector, by norm, in those directions) are reported as unidentifiable and get
no standard error, and those directions are left out of the covariance of
the others.  Rules that bind at the optimum (``active``) are equalities of
the linearized problem: the covariance is that of the steps in the null
space N of their gradients A, s^2 N (N^T J^T J N)^-1 N^T with
s^2 = r.r/(m - n + rank A).

The fit's box (each value between 1e-3 and 20 times its start: ``lower`` and
``upper``, the relative steps it allows) is an inequality.  Where a value lies
within :data:`NEAR` standard errors of its box, the estimate is not normal:
noise that would carry it across is cut off at the bound, and the values
correlated with it move with that cut.  Its spread is then that of the
linearized problem's estimate with the box: free estimates drawn from the
normal distribution above (:data:`SAMPLES`, a fixed seed), each projected onto
the box in the metric of J (the constrained least-squares step), their
covariance (as the normal covariance plus the draws' change of it, so a
value the box does not move keeps its error exactly).  For one value exactly
at its bound this is, in closed form, var = var_held + (1/2 - 1/(2 pi))
(var_free - var_held) for every value (var_held with the value an equality),
and 0.584 of its free error for the value itself.  On the HMMWV file, whose
fit puts FyS_2 at its lower bound, refits on noisy curves
(benchmarks/bench_fit_stderr.py) agree with these
errors (docs/model/fit.md#standard-errors).

``conditional`` gives, for the values the box affects, the smaller error they
would have with the values at a bound (``at_bounds``) held there as
equalities, where the reported one is more than :data:`CONDITIONAL` times
larger.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

#: Factor by which an error must exceed its value with the values at a bound held as
#: equalities for that one to be reported (``Identification.conditional``).
CONDITIONAL = 1.5
#: A box bound within this many standard errors of a value enters its error.
NEAR = 3.0
#: Draws of the linearized problem's estimate where a box bound is near; the spread's
#: sampling error is about 1/sqrt(2 SAMPLES) = 0.5 % of it.
SAMPLES = 20_000
#: At most this many near box bounds (2**NEAR_MAX active sets are tried per draw).
NEAR_MAX = 12


@dataclass(frozen=True, slots=True)
class Identification:
    stderr: dict
    correlated: list
    unidentifiable: list
    singular_values: list
    conditional: dict  # name -> stderr with the values at a bound held there


def identification(
    names,
    r,
    J,
    p0,
    tol: float,
    threshold: float,
    active=None,
    *,
    at_bounds=(),
    lower=None,
    upper=None,
) -> Identification:
    """Stderr per name (in the field's unit, None if unidentifiable), correlated pairs.

    ``active``: the gradients (rows) of the binding rules in the scaled values;
    ``lower``, ``upper``: the relative steps the fit's box allows each value (None:
    no box); ``at_bounds``: the names at a bound, for ``conditional``.
    """
    J = np.asarray(J, dtype=float)
    r = np.asarray(r, dtype=float)
    n = J.shape[1]
    _, S, Vt = np.linalg.svd(J, full_matrices=False)
    bad_names = {names[j] for j in _unidentifiable(S, Vt, tol)}
    floor = tol * S[0]  # the smallest singular value a determined direction has
    W = _steps(J, r, _null_space(active, n), floor)  # free estimate: delta = W xi
    cov = W @ W.T
    box = _near_box(W, lower, upper)
    if box is not None:  # the draws' change of the covariance, with the free draws as the
        # control variate: a value the box does not move keeps its normal error exactly
        xi = np.random.default_rng(0).standard_normal((SAMPLES, W.shape[1]))
        moved = _projected(xi, *box)
        cov = cov + np.cov((moved @ W.T).T) - np.cov((xi @ W.T).T)
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    stderr = {
        name: None if name in bad_names else float(sd[j] * abs(p0[j]))
        for j, name in enumerate(names)
    }
    correlated = []
    for i in range(n):
        for j in range(i + 1, n):
            if sd[i] > 0 and sd[j] > 0 and {names[i], names[j]}.isdisjoint(bad_names):
                rho = cov[i, j] / (sd[i] * sd[j])
                if abs(rho) > threshold:
                    correlated.append([names[i], names[j], float(rho)])
    conditional = {}
    if at_bounds and box is not None:
        held = np.eye(n)[[names.index(name) for name in at_bounds]]
        rules = np.zeros((0, n)) if active is None else np.asarray(active, float).reshape(-1, n)
        Wh = _steps(J, r, _null_space(np.vstack([rules, held]), n), floor)
        sdh = np.sqrt(np.maximum(np.einsum("ij,ij->i", Wh, Wh), 0.0))
        conditional = {
            name: float(sdh[j] * abs(p0[j]))
            for j, name in enumerate(names)
            if name not in at_bounds and stderr[name]
            and stderr[name] > CONDITIONAL * sdh[j] * abs(p0[j])
        }  # fmt: skip
    singular = [float(v) for v in S]
    return Identification(stderr, correlated, sorted(bad_names), singular, conditional)


def _unidentifiable(S: np.ndarray, Vt: np.ndarray, tol: float) -> list[int]:
    """The columns whose unit vector lies more than half in the directions J = U S Vt
    leaves undetermined (a norm: it does not depend on the basis SVD picks among equal
    values)."""
    weak = Vt[S <= tol * S[0]]
    return list(np.flatnonzero(np.linalg.norm(weak.T, axis=1) > 0.5)) if weak.size else []


def _null_space(A, n: int) -> np.ndarray:
    """A basis (columns) of the steps that keep the equalities A delta = 0."""
    A = np.zeros((0, n)) if A is None else np.asarray(A, dtype=float).reshape(-1, n)
    if not A.shape[0]:
        return np.eye(n)
    _, SA, VAt = np.linalg.svd(A)
    rank = int(np.sum(SA > 1e-9 * SA[0])) if SA.size else 0
    return VAt[rank:].T


def _steps(J: np.ndarray, r: np.ndarray, N: np.ndarray, floor: float) -> np.ndarray:
    """W with the free estimate's step delta = W xi, xi standard normal: in the null space
    N, the directions with a singular value above ``floor`` only, scaled by s / singular
    value."""
    s2 = float(r @ r) / max(J.shape[0] - N.shape[1], 1)
    if not N.shape[1]:
        return np.zeros((J.shape[1], 0))
    _, SN, VNt = np.linalg.svd(J @ N, full_matrices=False)
    keep = SN > floor
    return (N @ VNt[keep].T) * (np.sqrt(s2) / SN[keep])


def _near_box(W: np.ndarray, lower, upper):
    """The box bounds within NEAR errors of the value, as (B, h): B xi + h >= 0; None if
    none is near."""
    if lower is None and upper is None:
        return None
    sd = np.linalg.norm(W, axis=1)
    rows, offsets, gaps = [], [], []
    for bound, sign in ((lower, 1.0), (upper, -1.0)):
        if bound is None:
            continue
        slack = np.maximum(sign * -np.asarray(bound, dtype=float), 0.0)  # 0: on the bound
        for j in np.flatnonzero((slack < NEAR * sd) & (sd > 0)):
            rows.append(sign * W[j])
            offsets.append(slack[j])
            gaps.append(slack[j] / sd[j])
    if not rows:
        return None
    order = np.argsort(gaps)[:NEAR_MAX]  # the nearest; the rest are further than those
    return np.array(rows)[order], np.array(offsets)[order]


def _projected(xi: np.ndarray, B: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Each row of ``xi`` projected (Euclidean) onto {u: B u + h >= 0}.

    The projection is xi + B_S^T lam with lam = -M_SS^-1 (B_S xi + h_S) >= 0 for the
    active set S where every other bound holds (M = B B^T); the active sets are tried
    smallest first, so a draw inside the box stays where it is.
    """
    k = B.shape[0]
    M = B @ B.T
    q = xi @ B.T + h
    eps = 1e-10 * max(1.0, float(np.max(np.abs(M))))
    out, done = xi.copy(), (q >= -eps).all(axis=1)
    for size in range(1, k + 1):
        for S in combinations(range(k), size):
            todo = np.flatnonzero(~done)
            if not todo.size:
                return out
            S = list(S)
            try:
                lam = -np.linalg.solve(M[np.ix_(S, S)], q[todo][:, S].T).T
            except np.linalg.LinAlgError:  # dependent bounds: a smaller set covers them
                continue
            w = q[todo] + lam @ M[S]
            ok = (lam >= -eps).all(axis=1) & (w >= -eps).all(axis=1)
            out[todo[ok]] += lam[ok] @ B[S]
            done[todo[ok]] = True
    if not done.all():
        raise ArithmeticError("no active set projects a draw onto the fit's box")
    return out

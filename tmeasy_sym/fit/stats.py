"""Standard errors, correlations and identifiability of a fit (docs/model/fit.md).

From the Jacobian J of the weighted residuals with respect to the scaled
parameters z (each fitted value divided by its starting value) at the
optimum: the Gauss-Newton covariance s^2 (J^T J)^-1 with the residual
variance s^2 = r.r/(m - n), taken through the singular value decomposition
J = U S V^T.  Directions whose singular value is below ``tol`` times the
largest are not determined by the data: the parameters that carry them
(more than half of the parameter's unit vector, by norm, in those
directions) are reported as unidentifiable and get no
standard error, and those directions are left out of the covariance of the
others.  Rules that bind at the optimum (``active_rules``) and values held at
a bound of the fit (``at_bounds``) are equalities of the linearized problem:
the covariance is that of the steps in the null space N of their gradients
A, s^2 N (N^T J^T J N)^-1 N^T with s^2 = r.r/(m - n + rank A).  A value held
at a bound gets no standard error (its spread is not that of a normal
distribution); the values in a binding rule get the smaller errors of the
problem with that rule as an equality.

Holding a value at its bound makes the errors of the values tied to it
conditional on it: where one of them is more than :data:`CONDITIONAL` times
larger with the held values free (their bounds not equalities),
``conditional`` gives that larger error.  On the HMMWV file, whose fit holds
FyS_2 at its bound, refits on noisy curves (benchmarks/bench_fit_stderr.py)
spread FyS, syS and syS_2 between the two: the errors with the value held
are 0.71, 0.75 and 0.56 of the spread, those with it free 1.53, 1.51 and
2.02 (50 seeds).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Factor by which an error with the held values free must exceed the conditional one
#: to be reported (``Identification.conditional``).
CONDITIONAL = 1.5


@dataclass(frozen=True, slots=True)
class Identification:
    stderr: dict
    correlated: list
    unidentifiable: list
    singular_values: list
    conditional: dict  # name -> stderr with the values held at a bound free


def identification(
    names, r, J, p0, tol: float, threshold: float, active=None, at_bounds=()
) -> Identification:
    """Stderr per name (in the field's unit, None if unidentifiable or at a bound),
    correlated pairs; ``active`` the gradients (rows) of the binding rules in the scaled
    values, ``at_bounds`` the names held at a bound."""
    J = np.asarray(J, dtype=float)
    r = np.asarray(r, dtype=float)
    m, n = J.shape
    fixed = [names.index(name) for name in at_bounds]
    A = np.zeros((0, n)) if active is None else np.asarray(active, dtype=float).reshape(-1, n)
    A = np.vstack([A, np.eye(n)[fixed]])
    N = np.eye(n)
    if A.shape[0]:
        _, SA, VAt = np.linalg.svd(A)
        rank = int(np.sum(SA > 1e-9 * SA[0])) if SA.size else 0
        N = VAt[rank:].T  # the steps that keep the equalities
    s2 = float(r @ r) / max(m - N.shape[1], 1)
    # the names whose unit vector lies more than half in the directions the data leave
    # undetermined (a norm: it does not depend on the basis SVD picks among equal values)
    _, S, Vt = np.linalg.svd(J, full_matrices=False)
    good = S > tol * S[0]
    weak = np.linalg.norm(Vt[~good].T, axis=1) if (~good).any() else np.zeros(n)
    bad_names = {names[j] for j in np.flatnonzero(weak > 0.5)}
    cov = np.zeros((n, n))
    if N.shape[1]:  # the covariance of the steps that keep the equalities
        _, SN, VNt = np.linalg.svd(J @ N, full_matrices=False)
        keep = SN > tol * S[0]
        V = N @ VNt[keep].T
        cov = s2 * (V / SN[keep] ** 2) @ V.T
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    stderr = {
        name: None if name in bad_names or name in at_bounds else float(sd[j] * abs(p0[j]))
        for j, name in enumerate(names)
    }
    correlated = []
    for i in range(n):
        for j in range(i + 1, n):
            free = {names[i], names[j]}.isdisjoint(bad_names | set(at_bounds))
            if sd[i] > 0 and sd[j] > 0 and free:
                rho = cov[i, j] / (sd[i] * sd[j])
                if abs(rho) > threshold:
                    correlated.append([names[i], names[j], float(rho)])
    conditional = {}
    if at_bounds:
        free = identification(names, r, J, p0, tol, threshold, active).stderr
        conditional = {
            name: free[name]
            for name, value in stderr.items()
            if value and free[name] and free[name] > CONDITIONAL * value
        }
    return Identification(
        stderr, correlated, sorted(bad_names), [float(v) for v in S], conditional
    )

"""Standard errors, correlations and identifiability of a fit (docs/model/fit.md).

From the Jacobian J of the weighted residuals with respect to the scaled
parameters z (each fitted value divided by its starting value) at the
optimum: the Gauss-Newton covariance s^2 (J^T J)^-1 with the residual
variance s^2 = r.r/(m - n), taken through the singular value decomposition
J = U S V^T.  Directions whose singular value is below ``tol`` times the
largest are not determined by the data: the parameters that carry them
(|V| > 0.5 in such a direction) are reported as unidentifiable and get no
standard error, and those directions are left out of the covariance of the
others.  Rules that bind at the optimum (``active_rules``) are not taken
into account: the errors are those of the unconstrained problem there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class Identification:
    stderr: dict
    correlated: list
    unidentifiable: list
    singular_values: list


def identification(names, r, J, p0, tol: float, threshold: float) -> Identification:
    """Stderr per name (in the field's unit, None if unidentifiable), correlated pairs."""
    J = np.asarray(J, dtype=float)
    r = np.asarray(r, dtype=float)
    m, n = J.shape
    s2 = float(r @ r) / max(m - n, 1)
    _, S, Vt = np.linalg.svd(J, full_matrices=False)
    good = S > tol * S[0]
    bad_names = set()
    for k in np.flatnonzero(~good):
        bad_names |= {names[j] for j in np.flatnonzero(np.abs(Vt[k]) > 0.5)}
    V = Vt[good].T
    cov = s2 * (V / S[good] ** 2) @ V.T
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    stderr = {
        name: None if name in bad_names else float(sd[j] * abs(p0[j]))
        for j, name in enumerate(names)
    }
    correlated = []
    for i in range(n):
        for j in range(i + 1, n):
            if sd[i] > 0 and sd[j] > 0 and names[i] not in bad_names and names[j] not in bad_names:
                rho = cov[i, j] / (sd[i] * sd[j])
                if abs(rho) > threshold:
                    correlated.append([names[i], names[j], float(rho)])
    return Identification(stderr, correlated, sorted(bad_names), [float(s) for s in S])

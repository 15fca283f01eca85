"""The held car linearized about its creep state, differentiated symbolically.

:func:`tmeasy_sym.sim.hill.hold_linearization` gives the creep state and the
eigenvalues of the held car.  Here the same equilibrium is a CasADi
``rootfinder`` with the model parameters as its parameter, so the creep
state z*(p) is differentiable (implicit function theorem, inside CasADi), and
so is the Jacobian A(p) = d(ode)/dz at z*(p).  The eigenvalue lambda of the
oscillatory pair then has the derivative (simple eigenvalue, right and left
eigenvectors u, w of A)

    d(lambda)/dp = w^T (dA/dp) u / (w^T u),

from which follow the frequency |Im lambda|/(2*pi), the decay rate
-Re lambda and the damping ratio -Re lambda/|lambda|.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from tmeasy_sym.cache import cached, call_lock
from tmeasy_sym.sim.hill import check_holdable, creep_guess, creep_rootfinder, hold_equations
from tmeasy_sym.sim.simulation import structure_key

from .options import model_vector, parameter_indices, parameter_scales

#: Outputs of the linearized hold and their units.
LINEAR_UNITS = {
    "linearized_frequency_hz": "Hz",
    "decay_rate_1_s": "1/s",
    "damping_ratio": "-",
}


@cached()
def _jacobian_graph(tire, alpha, TBmax, indices):
    """(p_model, scale, guess) -> (creep state, A, dA/dq) with p = p0 + E*scale*q.

    The equilibrium and its Newton solver are :mod:`tmeasy_sym.sim.hill`'s
    (:func:`hold_equations`, :func:`creep_rootfinder`).
    """
    z, P, ode = hold_equations(tire, alpha=alpha, TBmax=TBmax)
    n = P.numel()
    root = creep_rootfinder(z, P, ode)
    A = ca.Function("A", [z, P], [ca.jacobian(ode, z)])
    P0, guess = ca.MX.sym("p_model", n), ca.MX.sym("guess", 3)
    scale, q = ca.MX.sym("scale", len(indices)), ca.MX.sym("q", len(indices))
    E = np.zeros((n, len(indices)))
    E[list(indices), range(len(indices))] = 1.0
    p = P0 + ca.mtimes(ca.DM(E), scale * q)
    state = root(guess, p)
    Am = A(state, p)
    dA = ca.jacobian(ca.vec(Am), q)
    zero = ca.DM.zeros(len(indices))
    outs = [ca.substitute(e, q, zero) for e in (state, Am, dA)]
    return ca.Function("hold_jacobian", [P0, scale, guess], outs)


def linearized_hold(tire, car, *, alpha_deg: float, TBmax: float, parameters):
    """Frequency, decay and damping of the held car and their derivatives.

    Parameters
    ----------
    tire, car : parameters
    alpha_deg : float
        Slope [deg].
    TBmax : float
        Brake capacity of the hold [N m].
    parameters : sequence of str
        Model values to differentiate with respect to.

    Returns
    -------
    values : dict of float, keyed as LINEAR_UNITS
    derivatives : dict of ndarray (len(parameters),), d/dp in units per parameter unit
    """
    indices = parameter_indices(tire, parameters)
    check_holdable(tire, car, alpha_deg=alpha_deg, TBmax=TBmax)
    graph = _jacobian_graph(structure_key(tire), math.radians(alpha_deg), TBmax, indices)
    P = model_vector(tire, car)
    scale = parameter_scales(P[list(indices)])
    guess = creep_guess(tire, car, math.radians(alpha_deg))
    with call_lock(graph):  # holds a rootfinder: one thread at a time
        _, A, dA = (np.array(v) for v in graph(P, scale, guess))
    lam, dlam = _pair_derivative(A, dA.reshape(3, 3, -1, order="F"))
    dlam = dlam / scale
    modulus = abs(lam)
    dmod = (lam.real * dlam.real + lam.imag * dlam.imag) / modulus
    values = {
        "linearized_frequency_hz": abs(lam.imag) / (2 * math.pi),
        "decay_rate_1_s": -lam.real,
        "damping_ratio": -lam.real / modulus,
    }
    derivatives = {
        "linearized_frequency_hz": np.sign(lam.imag) * dlam.imag / (2 * math.pi),
        "decay_rate_1_s": -dlam.real,
        "damping_ratio": -(dlam.real * modulus - lam.real * dmod) / modulus**2,
    }
    return {k: float(v) for k, v in values.items()}, derivatives


def _pair_derivative(A: np.ndarray, dA: np.ndarray):
    """The eigenvalue with the largest imaginary part and its derivatives."""
    lam, right = np.linalg.eig(A)
    k = int(np.argmax(lam.imag))
    lam_left, left = np.linalg.eig(A.T)
    w = left[:, int(np.argmin(np.abs(lam_left - lam[k])))]
    u = right[:, k]
    dlam = np.einsum("i,ijm,j->m", w, dA, u) / (w @ u)
    return lam[k], dlam

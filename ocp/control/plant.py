"""The plant: the quarter car on the true road, integrated with IDAS sample by sample.

``quarter_car_function`` with the true friction profile (a
``tmeasy_sym.road.friction.FrictionProfile``, None for the uniform ``mu``),
the brake capacity held over each sample (zero-order hold).  The
controller never sees the profile: only the plant's state, optionally with
noise (:func:`measure`).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from tmeasy_sym.cache import call_lock, keyed_cache
from tmeasy_sym.errors import IntegratorError
from tmeasy_sym.model.functions import car_vector, quarter_car_function, tire_vector
from tmeasy_sym.params.layout import car_layout, tire_layout
from tmeasy_sym.params.parameters import QuarterCarParameters, TireParameters
from tmeasy_sym.sim.simulation import structure_key
from tmeasy_sym.sundials import captured, failure

_PLANTS = keyed_cache("ocp.control.plant._PLANTS")


def _integrator(tire: TireParameters, friction, sample_s: float) -> ca.Function:
    key = (structure_key(tire), friction, sample_s)
    if key not in _PLANTS:
        road = () if friction is None else (friction,)
        F = quarter_car_function(tire, "SX", *road)
        x = ca.SX.sym("x", 4)
        nt, nc = tire_layout(tire).size, car_layout().size
        p = ca.SX.sym("p", 2 + nt + nc)
        ode = F(x, 0.0, p[0], p[1], p[2 : 2 + nt], p[2 + nt :])[0]
        opts = {"reltol": 1e-8, "abstol": 1e-10, "max_num_steps": 20_000}
        _PLANTS[key] = ca.integrator(
            "nmpc_plant", "idas", {"x": x, "p": p, "ode": ode}, 0.0, sample_s, opts
        )
    return _PLANTS[key]


class Plant:
    """The true car: :meth:`step` advances it by one sample at a held capacity.

    Parameters
    ----------
    tire, car : parameters
    friction : FrictionProfile or None
        The true road (a factor on ``tire.mu`` along x).
    alpha : float
        Slope [rad].
    sample_s : float
        Sample time [s].
    """

    def __init__(
        self,
        tire: TireParameters,
        car: QuarterCarParameters,
        friction,
        alpha: float,
        sample_s: float,
    ) -> None:
        self.integrator = _integrator(tire, friction, sample_s)
        self.rest = np.concatenate([[alpha], tire_vector(tire), car_vector(car)])
        road = () if friction is None else (friction,)
        self.outputs = quarter_car_function(tire, "SX", *road)
        self.p_tire, self.p_car, self.alpha = tire_vector(tire), car_vector(car), alpha

    def step(self, x: np.ndarray, capacity: float) -> np.ndarray:
        """The state after one sample with the brake capacity [N m] held.

        Raises
        ------
        IntegratorError
            IDAS failed (its message).
        """
        p = np.concatenate([[capacity], self.rest])
        try:
            with call_lock(self.integrator), captured() as messages:
                return np.array(self.integrator(x0=x, p=p)["xf"]).ravel()
        except RuntimeError as err:
            raise IntegratorError(f"plant: IDAS failed: {failure(err, messages)}") from None

    def evaluate(self, X: np.ndarray, capacity: np.ndarray) -> dict[str, np.ndarray]:
        """Fx [N], applied TB [N m] and sxN [-] along states X (4 x n) and capacities."""
        n = X.shape[1]
        out = self.outputs.map(n)(X, 0.0, capacity[None, :], self.alpha, self.p_tire, self.p_car)
        return {
            "Fx [N]": np.array(out[1]).ravel(),
            "TB [N m]": np.array(out[2]).ravel(),
            "sxN [-]": np.array(out[3]).ravel(),
        }


def measure(x: np.ndarray, scale: np.ndarray, sigma: float, rng) -> np.ndarray:
    """The measured state: x + sigma*scale*N(0, 1) per state (x itself for sigma = 0)."""
    if sigma == 0:
        return np.array(x, dtype=float)
    return x + sigma * scale * rng.standard_normal(x.shape)

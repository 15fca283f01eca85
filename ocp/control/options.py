"""Options of the closed-loop braking controller (:mod:`ocp.control`).

:class:`NmpcOptions` is the controller (sample time, horizon, nodes, weights)
and :class:`EstimatorOptions` the friction estimator; both are frozen data,
validated here, varied with ``dataclasses.replace``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tmeasy_sym.errors import ParameterError


def _positive(name: str, value: float, upper: float = math.inf) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and 0 < value <= upper):
        raise ParameterError(name, value, f"must be a finite number in (0, {upper:g}]")


@dataclass(frozen=True, slots=True, kw_only=True)
class NmpcOptions:
    """The receding-horizon controller.

    Attributes
    ----------
    sample_s : float
        Sample time Ts [s] (default 2 ms): one estimator update and one
        real-time iteration per sample, the brake capacity held over it.
    horizon_s : float
        Prediction horizon H [s] (default 0.05 s, a few wheel-tire time
        constants; the terminal cost carries the rest of the stop).
    nodes : int
        Control intervals N of the horizon (default 10): the first is one
        sample long, the other N - 1 share H - Ts equally.
    substeps : int
        RK4 steps per interval of the prediction (default 1).
    slip_margin : float
        The slip bound sxN >= -(1 - slip_margin)*sxM(mu_est) (default 0.01, as
        the braking OCP's).
    weight_rate : float
        Weight of the squared change of u = capacity/TBmax between intervals.
    weight_pull : float
        Weight of (1 - u)^2 per interval: the demand saturates to TBmax where
        the cost no longer depends on it (the wheel held at stand-still).
    weight_prox : float
        Weight of the squared step of u from the shifted previous solution (the
        real-time iteration's Levenberg-Marquardt term).  Measured on the
        1.0 -> 0.3 jump: 0.001, 0.01, 0.05 stop at 61.84, 61.77, 61.42 m; on
        mu = 1, 0.001 stops 0.2 % shorter than 0.15 (a slower onset).
    weight_slack : float
        Linear and quadratic weight of the slack of the soft slip and v >= 0
        bounds (the slack in units of sxM and of 1 % of v0); 1 is above the
        bounds' multipliers (about 0.15), so the soft bounds are exact.
    weight_hold : float
        Weight of the squared change of u from the last sample's control, scaled
        by (sxM(mu)/sxM(mu_est))^2 (the slip bound's units).  It damps the
        sample-to-sample cycle of the brake on a low friction but slows the
        onset.  Measured from 20 m/s: 0 (default), 0.01, 0.02 stop the
        1.0 -> 0.3 jump at 1.0233, 1.0173, 1.0123 times the optimum, and
        mu = 1 at 25.290, 25.325, 25.322 m (the slip controller: 25.312 m), all
        three measured without ``weight_trust`` (which removes that cycle).
    weight_trust : float
        Weight of the squared change of the predicted slips by the step, in units of
        the slip bound (sxM_est, widened at the end of the stop): a Levenberg-Marquardt
        term in the slip's own space, weight_trust*|J_s du/(sxM_est*(1 + widen))|^2,
        J_s the slips' Jacobian in u.  A step in u that moves the slip by a sxM costs
        the same on every road (a low friction has a narrow bound that a small step of
        u crosses), so the one Gauss-Newton step no longer overshoots where the
        linearization is poor: the slip near its peak, the tire's force there no longer
        growing with it.  Without it (0) the brake cycled from sample to sample after
        the 1.0 -> 0.3 jump (0 to 600 N m) and on the hmmwv tire, its mean slip short
        of the peak's.  Measured from 20 m/s, over the open-loop optimum, for
        0, 0.003, 0.01, 0.03 (default), 0.1: the 1.0 -> 0.3 jump 1.0233, 1.0078,
        1.0073, 1.0073, 1.0087 (with noise 0.02: 1.0687, 1.0570, 1.0412, 1.0289,
        1.0235), the hmmwv tire 1.0952, 1.0071, 1.0070, 1.0065, 1.0074, mu = 1
        1.0052, 1.0051, 1.0051, 1.0052, 1.0053.
    """

    sample_s: float = 0.002
    horizon_s: float = 0.05
    nodes: int = 10
    substeps: int = 1
    slip_margin: float = 0.01
    weight_rate: float = 1e-3
    weight_pull: float = 1e-4
    weight_prox: float = 0.05
    weight_slack: float = 1.0
    weight_hold: float = 0.0
    weight_trust: float = 0.03

    def __post_init__(self) -> None:
        _positive("sample_s", self.sample_s, 0.1)
        _positive("horizon_s", self.horizon_s, 5.0)
        for name in ("nodes", "substeps"):
            value = getattr(self, name)
            if not (isinstance(value, int) and 1 <= value <= 200):
                raise ParameterError(name, value, "must be an integer from 1 to 200")
        if self.nodes < 2:
            raise ParameterError("nodes", self.nodes, "must be at least 2")
        if not self.horizon_s > self.sample_s * 1.5:
            raise ParameterError(
                "horizon_s", self.horizon_s, f"must exceed 1.5 samples ({self.sample_s:g} s)"
            )
        if not (0 <= self.slip_margin < 1):
            raise ParameterError("slip_margin", self.slip_margin, "must be in [0, 1)")
        for name in (
            "weight_rate",
            "weight_pull",
            "weight_prox",
            "weight_slack",
            "weight_hold",
            "weight_trust",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(name, value, "must be finite and >= 0")


@dataclass(frozen=True, slots=True, kw_only=True)
class EstimatorOptions:
    """The extended Kalman filter on (x, v, Omega, xe, mu).

    :func:`~ocp.control.formulation.estimator_function` builds it from these options.

    Attributes
    ----------
    mu_guess : float or None
        Prior of the road friction [-]; None: the tire's nominal ``mu``.
    mu_sigma0 : float
        Prior standard deviation of mu [-].
    mu_walk : float
        Standard deviation of mu's random walk per second, sqrt(s) scaled [-/sqrt(s)]:
        how fast mu drifts between the jumps that ``jump_sigma`` follows.  Small
        (default 0.01): a fast walk (2.0, the default before the jump test) follows
        measurement noise, and with ``--noise 0.02`` the estimate on the hmmwv tire
        scattered by 13 % and the wheel locked for 1 to 2 s.
    state_walk : float
        Process noise of the states per sample, as a fraction of their scales.
    measurement_floor : float
        Smallest measurement standard deviation, as a fraction of the scales
        (the filter's R uses max(noise, floor)).
    mu_min, mu_max : float
        The estimate is kept in [mu_min, mu_max].
    jump_sigma : float
        A change of the road: where the innovations' normalized square (the
        measured state against the prediction, in the units of its covariance S)
        exceeds ``jump_nis``, mu's variance grows by jump_sigma^2 (from the next
        sample on: that sample's gain reads only mu's covariance with the measured
        states), so a jump is followed within a few samples while mu stays steady
        under noise.  0 turns the test off.
    jump_nis : float
        Threshold of the test: 23.5 is chi-square with 4 degrees of freedom at
        1 - 1e-4 (a false alarm every 10,000 samples of pure noise, 20 s at 2 ms).
    force_floor : bool
        Keep the estimate at least |Fx|/FxM(mu = 1) of the estimated state (the road
        carries at least the force the tire transmits; FxM is proportional to mu).
        Below the peak slip the force does not depend on mu, so an estimate that
        fell too low (a false alarm, noise) would hold the slip there, where nothing
        shows it wrong: the paper tire on mu = 0.3 with noise 0.02 then crept at
        5 m/s with the estimate at mu_min.
    mu_fall_max : float
        The largest factor by which one sample lowers the estimate (default 1.5; inf:
        no limit); it rises without limit.  An estimate too low is not seen below the
        peak slip, one too high is (the wheel slides beyond the peak).  Without it a
        first measurement 2.5 standard deviations off (``--seed 3``) took the estimate
        to mu_min in one update, and the hmmwv tire on mu = 0.3 stopped at 1.34 times
        the optimum; a drop 1.0 -> 0.3 takes three samples.
    jump_window : int
        Samples W of the drift test (default 25, 50 ms at 2 ms; 0 turns it off): the
        whitened innovations' running mean (weight 2/(W + 1)), its square normalized
        by its variance under noise alone, against ``jump_nis``, where the mean would
        raise mu (the sign of mu's gain on it).  Both ways, it fired at low speed,
        where the slip's noise biases the prediction, and the estimate fell to mu_min
        in 25 samples (the paper tire on mu = 0.3, ``--seed 4``).  It sees a change of
        the road that no single sample shows: a rise 0.3 -> 1.0 under noise 0.02 moves
        each sample's innovation by about one standard deviation, and without the test
        the estimate took 0.5 s and more to follow it (up to 1.5 times the optimum's
        stop, ``--seed 2, 3, 5``).  Where it fires, mu's variance opens as with a
        single sample's alarm and the mean starts anew.
    """

    mu_guess: float | None = None
    mu_sigma0: float = 0.3
    mu_walk: float = 0.01
    state_walk: float = 1e-3
    measurement_floor: float = 1e-3
    mu_min: float = 0.05
    mu_max: float = 2.0
    jump_sigma: float = 1.0
    jump_nis: float = 23.5
    force_floor: bool = True
    mu_fall_max: float = 1.5
    jump_window: int = 25

    def __post_init__(self) -> None:
        if self.mu_guess is not None:
            _positive("mu_guess", self.mu_guess, 5.0)
        for name in ("mu_sigma0", "mu_walk", "state_walk", "measurement_floor"):
            _positive(name, getattr(self, name))
        _positive("mu_min", self.mu_min)
        if not (math.isfinite(self.jump_sigma) and self.jump_sigma >= 0):
            raise ParameterError("jump_sigma", self.jump_sigma, "must be finite and >= 0")
        _positive("jump_nis", self.jump_nis)
        if not (isinstance(self.mu_fall_max, (int, float)) and self.mu_fall_max > 1):
            raise ParameterError("mu_fall_max", self.mu_fall_max, "must be > 1 (inf: no limit)")
        if not (isinstance(self.jump_window, int) and 0 <= self.jump_window <= 10_000):
            raise ParameterError(
                "jump_window", self.jump_window, "must be an integer from 0 to 10000"
            )
        if not self.mu_max > self.mu_min:
            raise ParameterError("mu_max", self.mu_max, f"must exceed mu_min = {self.mu_min}")

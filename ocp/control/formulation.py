"""The controller's model and its two per-sample pieces as CasADi Functions.

Why not ocp.core's transcription
--------------------------------
ocp.core transcribes a free-end-time problem with Radau collocation and
solves it with IPOPT to convergence.  A real-time iteration needs the
opposite: a fixed, short horizon from the measured state, one
linearization and one QP per sample, and everything code-generatable (IPOPT
is not).  So the short-horizon problem is built here directly with CasADi:
explicit RK4 single shooting on a fixed grid, condensed into a dense QP in
the controls, solved by ``qrqp`` (CasADi's active-set QP, which generates C;
``hpipm`` refuses a condensed QP's dense constraint matrix and a
stage-wise one would need the multiple-shooting layout and its
sensitivities per stage for no gain at N = 10).  What is taken from the
project: the model Function (``quarter_car_function``, the plant's own
model), the tire's peak slip and force at the load (:mod:`ocp.core.tire`) and
the layouts of the parameter vectors.

The model
---------
The quarter car with the dry-friction brake, the brake *capacity*
c = u*TBmax, U_MIN <= u <= 1, as the input (the plant's model: the wheel holds
at stand-still whatever the sign of the tire force) on a uniform road of
friction mu (the estimate), the slope alpha known.

The problem of one sample (horizon H, N intervals, the first one Ts long)
------------------------------------------------------------------------
minimize over u_0..u_{N-1}

    (x_N - x_0 + v_N^2/(2*a_est)) / (max(v_0, 1)*H)           (the stop's remainder)
    + weight_rate*sum (u_k - u_{k-1})^2 + weight_pull*sum (1 - u_k)^2
    + weight_prox*sum (u_k - ubar_k)^2 + weight_slack*(e + e^2)
    + weight_hold*(sxM/sxM_est)^2*(u_0 - u_last)^2     (u_last: the last sample's)
    + weight_trust*|J_s (u - ubar)|^2/(sxM_est*(1 + widen))^2
                              (J_s: the predicted slips' Jacobian in u; widen below)

subject to sxN(X_k) + e*sxM_est >= -(1 - slip_margin)*sxM_est*(1 + widen),
widen = min((L/d)^8, 30),
v_k + e*V_TOLERANCE*v_ref >= 0 (k = 1..N), e >= 0, U_MIN <= u_k <= 1.  The terminal term is
the point mass's remaining distance at a_est = mu_est/mu0*FxM(Fz)/m +
g*sin(alpha) (at least 0.5 m/s^2): a short horizon then wants what the whole
stop wants, the largest deceleration.  The slip bound keeps the slip on the
stable side of the characteristic's kink at sM (as the braking OCP's bound
does, ocp/problems/braking/transcription.py "The slip bound"), soft so that every linearized
QP is feasible.  The bound widens by a steep power of the ratio of the
tire's relaxation length L = FxM/(sxM*cx) (0.18 m for the paper tire,
independent of mu) to the remaining point-mass distance d = v_0^2/(2*a_est)
(WIDEN_POWER, capped at WIDEN_MAX): a stop shorter than L
is over before the force follows the slip, and there, as in the braking
OCP (which frees the slip of such stops), the optimal slip lies beyond
sxM, up to the locked wheel.  The stand-still needs no switch: once the wheel is held by
the dry-friction brake the cost no longer depends on u, and ``weight_pull``
saturates the demand to TBmax; v >= 0 keeps the controller from releasing
the car down a slope (rolling back would shorten x).

The real-time iteration: one Gauss-Newton SQP step from the shifted previous
solution ubar (the distance term is linear in x_N, v_N^2 is a square: its
Gauss-Newton Hessian is J_v' J_v / a_est; the regularizations are exact
quadratics), linearized at the rollout of ubar from the estimated state.  The
weight_trust term is the step's Levenberg-Marquardt term in the slip's own units:
without it the one step overshot where the linearization is poor (the slip near the
peak, where the force no longer grows with it), most on a low friction, whose narrow
bound a small step of u crosses, and the brake cycled from sample to sample (after
the 1.0 -> 0.3 jump between 0 and 600 N m, its mean slip short of the peak's; on the
hmmwv tire, 9.5 % longer than the optimum).  Divided by the widened bound, it fades
at the end of the stop, where the slip is free and grows fast in u as v falls.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from tmeasy_sym.model.combined import load_ratio, normalizing_factors_of
from tmeasy_sym.model.functions import quarter_car_function
from tmeasy_sym.params.layout import (
    ParameterLayout,
    ParameterValues,
    TireValues,
    car_layout,
    tire_layout,
)
from tmeasy_sym.params.parameters import TireParameters

from ..core.tire import peak_force, peak_slip
from .options import EstimatorOptions, NmpcOptions

#: Scenario values of the kernel's parameter vector, ahead of p_tire and p_car.
SCENARIO = ("TBmax", "alpha", "v_ref", "x_ref", "noise")
#: Smallest deceleration [m/s^2] of the terminal cost.
A_MIN = 0.5
#: The v >= 0 rows are scaled by V_TOLERANCE*v_ref: one unit of slack is that speed.
V_TOLERANCE = 0.01
#: Smallest u = capacity/TBmax: at u = 0 the dry-friction brake's clip(., -c, c) has a
#: zero derivative in c (CasADi's fmin at a tie), and the QP would not see the brake.
U_MIN = 1e-3
#: The slip bound is widened by min((L/d)^WIDEN_POWER, WIDEN_MAX) (module docstring): a
#: steep power lifts it where the remaining stop d becomes shorter than L and leaves it
#: alone before (measured on mu = 1: powers 1, 2, 4 lock the wheel early and stop 0.2 to
#: 0.3 % longer than 8); the cap keeps the QP's numbers moderate.
WIDEN_POWER = 8
WIDEN_MAX = 30.0
#: Upper bound of the slack (a finite bound keeps the QP's numbers moderate).
SLACK_MAX = 100.0


def kernel_layout(tire: TireParameters) -> ParameterLayout:
    """Layout of the kernel's parameter vector: scenario, p_tire, p_car."""
    scenario = ParameterLayout.group("scenario", SCENARIO)
    return ParameterLayout.concat(scenario, tire_layout(tire), car_layout())


def interval_lengths(options: NmpcOptions) -> np.ndarray:
    """Lengths [s] of the N intervals: Ts, then (H - Ts)/(N - 1) each."""
    rest = (options.horizon_s - options.sample_s) / (options.nodes - 1)
    return np.array([options.sample_s, *([rest] * (options.nodes - 1))])


def shift_matrix(options: NmpcOptions) -> np.ndarray:
    """S with ubar = S @ u_prev: the previous solution one sample later.

    Interval k of the new grid takes the previous control whose interval holds
    its midpoint shifted by Ts (the last one keeps the last control).
    """
    h = interval_lengths(options)
    starts = np.concatenate([[0.0], np.cumsum(h)])
    mid = 0.5 * (starts[:-1] + starts[1:]) + options.sample_s
    idx = np.minimum(np.searchsorted(starts, mid, side="right") - 1, options.nodes - 1)
    S = np.zeros((options.nodes, options.nodes))
    S[np.arange(options.nodes), idx] = 1.0
    return S


class Model:
    """Symbolic pieces on the kernel parameter vector ``par`` (SX)."""

    def __init__(self, tire: TireParameters, par: ca.SX) -> None:
        self.tire = tire
        self.layout = kernel_layout(tire)
        self.car_function = quarter_car_function(tire, "SX")
        self.par = par
        named = self.layout.unpack(par)
        self.scenario = {n: named[n] for n in SCENARIO}
        self.p_tire = self.layout.part(par, "tire")
        self.p_car = self.layout.part(par, "car")
        self.mu_index = tire_layout(tire).index("mu")
        self.car = ParameterValues.from_vector(car_layout(), self.p_car)

    def tire_with(self, mu) -> ca.SX:
        """p_tire with the road friction mu."""
        i = self.mu_index
        return ca.vertcat(self.p_tire[:i], mu, self.p_tire[i + 1 :])

    def rhs(self, state, capacity, mu):
        """(ode, sxN) of the car at the brake capacity [N m] on the friction mu."""
        alpha = self.scenario["alpha"]
        out = self.car_function(state, 0.0, capacity, alpha, self.tire_with(mu), self.p_car)
        return out[0], out[3]

    def rk4(self, state, capacity, mu, h, steps: int):
        """State after h [s] with the capacity held (``steps`` RK4 steps)."""
        dt = h / steps
        for _ in range(steps):
            k1 = self.rhs(state, capacity, mu)[0]
            k2 = self.rhs(state + dt / 2 * k1, capacity, mu)[0]
            k3 = self.rhs(state + dt / 2 * k2, capacity, mu)[0]
            k4 = self.rhs(state + dt * k3, capacity, mu)[0]
            state = state + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return state

    def peak(self, mu):
        """(sxM/hx, FxM) [-], [N] on the friction mu at the car's load."""
        tv = TireValues.from_vector(self.tire, self.tire_with(mu))
        Fz = self.car["m"] * self.car["g"] * ca.cos(self.scenario["alpha"])
        hx = normalizing_factors_of(tv, load_ratio(tv, Fz))[0]
        return peak_slip(self.tire, tv, Fz) / hx, peak_force(self.tire, tv, Fz)

    def scales(self) -> ca.SX:
        """Scales of (x, v, Omega, xe) [m, m/s, rad/s, m] (the noise's and the filter's)."""
        tv = TireValues.from_vector(self.tire, self.p_tire)
        Fz = self.car["m"] * self.car["g"] * ca.cos(self.scenario["alpha"])
        v_ref = self.scenario["v_ref"]
        xe_ref = peak_force(self.tire, tv, Fz) / tv["cx"]
        return ca.vertcat(self.scenario["x_ref"], v_ref, v_ref / self.car["r"], xe_ref)


#: Entries of the filter's state z: the estimate (x, v, Omega, xe, mu) and the running
#: mean of the whitened innovations (4) that the drift test reads.
Z_SIZE = 9


def initial_estimate(y, mu: float) -> np.ndarray:
    """The filter's state z at the first sample: the measured state y, the prior mu and
    no innovations yet."""
    return np.concatenate([np.asarray(y, dtype=float).ravel(), [float(mu)], np.zeros(4)])


def estimator_function(tire: TireParameters, nmpc: NmpcOptions, est: EstimatorOptions):
    """The EKF step ``(y, capacity, z, P, par) -> (z_new, P_new)``.

    z = (x, v, Omega, xe, mu, and the whitened innovations' running mean, 4)
    (:data:`Z_SIZE`, :func:`initial_estimate`), P the covariance of the estimate
    (5x5, column-major in a vector of 25).  Predict over one sample Ts with the capacity [N m]
    applied during it (RK4, mu a random walk of ``mu_walk``*sqrt(Ts)), then
    update with the measured state y (all four states; R =
    (max(noise, floor)*scale)^2).  The measurement model is the wheel and
    tire dynamics themselves: mu is seen through the innovations of v,
    Omega and xe wherever the force depends on mu (near and beyond the
    peak), and keeps its value (with a growing variance) where it does not.
    Where the innovations' normalized square exceeds ``jump_nis`` (a change of
    the road), mu's variance grows by ``jump_sigma``^2 (it acts from the next
    sample on: this sample's gain does not read it), and so it does where the
    innovations' running mean over ``jump_window`` samples lies beyond what the
    noise explains (a change no single sample shows); one sample lowers the
    estimate by at most the factor ``mu_fall_max``; with ``force_floor`` the
    estimate is kept at least |Fx|/FxM(mu = 1) of the updated state
    (:class:`~ocp.control.options.EstimatorOptions`).
    """
    layout = kernel_layout(tire)
    par = ca.SX.sym("par", layout.size)
    m = Model(tire, par)
    y, cap = ca.SX.sym("y", 4), ca.SX.sym("capacity")
    z, Pv = ca.SX.sym("z", Z_SIZE), ca.SX.sym("P", 25)
    P = ca.reshape(Pv, 5, 5)
    mu = z[4]
    mean = z[5:9]
    state_next = m.rk4(z[:4], cap, mu, nmpc.sample_s, 1)
    z_pred = ca.vertcat(state_next, mu)
    A = ca.jacobian(z_pred, z[:5])
    scale = m.scales()
    q = ca.vertcat((est.state_walk * scale) ** 2, est.mu_walk**2 * nmpc.sample_s)
    P_pred = A @ P @ A.T + ca.diag(q)
    sigma = ca.fmax(m.scenario["noise"], est.measurement_floor)
    R = ca.diag((sigma * scale) ** 2)
    Hm = ca.horzcat(ca.SX.eye(4), ca.SX.zeros(4, 1))
    S = Hm @ P_pred @ Hm.T + R
    if est.jump_sigma:
        # a change of the road: innovations beyond what the noise explains (their
        # normalized square above jump_nis) open mu's variance by jump_sigma^2.  Neither
        # S nor this sample's gain reads P[4, 4] (only mu's covariance with the measured
        # states), so the opened variance acts from the next sample on, where the
        # prediction's Jacobian couples it into the states and their innovations move mu.
        nu = y - z_pred[:4]
        nis = ca.dot(nu, ca.solve(S, nu))
        alarm = nis > est.jump_nis
        if est.jump_window:
            # the drift test: the running mean of the whitened innovations (L^-1 nu, S =
            # L L'), N(0, I*lam/(2 - lam)) under noise alone, normalized to chi-square(4)
            lam = 2.0 / (est.jump_window + 1)
            L = ca.chol(S).T
            mean = (1 - lam) * mean + lam * ca.solve(L, nu)
            drift = ca.dot(mean, mean) * (2 - lam) / lam
            # only where the mean says the road is better than the estimate: the
            # direction of mu's gain, P[4, :4] S^-1 (L mean)
            rising = ca.dot(P_pred[4, :4].T, ca.solve(S, L @ mean)) > 0
            fired = ca.logic_and(drift > est.jump_nis, rising)
            alarm = ca.logic_or(alarm, fired)
            mean = ca.if_else(fired, ca.DM.zeros(4), mean)
        P_pred[4, 4] += ca.if_else(alarm, est.jump_sigma**2, 0.0)
    K = ca.solve(S, Hm @ P_pred).T
    z_new = z_pred + K @ (y - z_pred[:4])
    if math.isfinite(est.mu_fall_max):
        # an estimate too low is not seen below the peak slip (the force does not depend
        # on mu there), one too high is (the wheel slides): one sample lowers it by at
        # most a factor mu_fall_max
        z_new[4] = ca.fmax(z_new[4], z_pred[4] / est.mu_fall_max)
    IKH = ca.SX.eye(5) - K @ Hm
    P_new = IKH @ P_pred @ IKH.T + K @ R @ K.T
    P_new = 0.5 * (P_new + P_new.T)
    floor = est.mu_min
    if est.force_floor:
        # the road carries at least the force the tire transmits: |Fx| <= FxM(mu), FxM
        # proportional to mu
        Fx = m.car_function(
            z_new[:4], 0.0, cap, m.scenario["alpha"], m.tire_with(z_new[4]), m.p_car
        )[1]
        floor = ca.fmax(floor, ca.fabs(Fx) / m.peak(1.0)[1])
    z_new = ca.vertcat(z_new[:4], ca.fmin(ca.fmax(z_new[4], floor), est.mu_max), mean)
    return ca.Function(
        "nmpc_ekf",
        [y, cap, z, Pv, par],
        [z_new, ca.reshape(P_new, 25, 1)],
        ["y", "capacity", "z", "P", "par"],
        ["z_new", "P_new"],
        {"cse": True},
    )


def slip_bound_terms(m: Model, x0, mu):
    """(sxM_est, a_est, widen) of the state x0 on the friction mu (module docstring):
    the slip bound is -(1 - slip_margin)*sxM_est*(1 + widen)."""
    sM, FM = m.peak(mu)
    a_est = ca.fmax(FM / m.car["m"] + m.car["g"] * ca.sin(m.scenario["alpha"]), A_MIN)
    relax = FM / (sM * m.tire_with(mu)[tire_layout(m.tire).index("cx")])
    remaining = x0[1] ** 2 / (2 * a_est)
    widen = ca.fmin((relax / ca.fmax(remaining, 1e-6)) ** WIDEN_POWER, WIDEN_MAX)
    return sM, a_est, widen


def qp_data_function(tire: TireParameters, nmpc: NmpcOptions) -> ca.Function:
    """The condensed Gauss-Newton QP of one sample (module docstring).

    ``(z, ubar, u_last, par) -> (H, g, A, lba, lbx, ubx)`` in the variables
    (du_0..du_{N-1}, e); rows of A: the N slip bounds (in units of sxM_est), then the
    N v >= 0 (in units of V_TOLERANCE*v_ref), each with the slack's coefficient 1:
    rows of one scale, which qrqp needs (unscaled, it stalled or returned an
    infeasible point).
    """
    N = nmpc.nodes
    par = ca.SX.sym("par", kernel_layout(tire).size)
    m = Model(tire, par)
    z, u = ca.SX.sym("z", 5), ca.SX.sym("ubar", N)
    u_last = ca.SX.sym("u_last")
    x0, mu = z[:4], z[4]
    TBmax = m.scenario["TBmax"]
    h = interval_lengths(nmpc)
    X, slips, speeds = x0, [], []
    for k in range(N):
        X = m.rk4(X, u[k] * TBmax, mu, float(h[k]), nmpc.substeps)
        slips.append(m.rhs(X, u[k] * TBmax, mu)[1])
        speeds.append(X[1])
    slips, speeds = ca.vertcat(*slips), ca.vertcat(*speeds)
    sM, a_est, widen = slip_bound_terms(m, x0, mu)
    length = ca.fmax(x0[1], 1.0) * nmpc.horizon_s
    vN = X[1]
    econ = (X[0] - x0[0] + vN**2 / (2 * a_est)) / length
    Jv = ca.jacobian(vN, u)
    g_u = ca.jacobian(econ, u).T
    H_u = Jv.T @ Jv / (a_est * length)
    D = np.diff(np.eye(N), axis=0)  # (N-1) x N: u_{k+1} - u_k
    DtD = ca.DM(D.T @ D)
    H_u += 2 * nmpc.weight_rate * DtD + 2 * (nmpc.weight_pull + nmpc.weight_prox) * ca.DM.eye(N)
    J_slip = ca.jacobian(slips, u)
    if nmpc.weight_trust:
        # the step's change of the predicted slips, in units of the (widened) slip bound
        Js = J_slip / (sM * (1 + widen))
        H_u += 2 * nmpc.weight_trust * Js.T @ Js
    g_u += 2 * nmpc.weight_rate * DtD @ u - 2 * nmpc.weight_pull * (1 - u)
    # the change from the control applied over the last sample (damps a 2-sample cycle)
    # in units of the slip bound: (sM_nominal/sM_est)^2, so that a low friction (a narrow
    # bound that the same step of u crosses at once) is damped alike
    sM_nominal = m.peak(m.p_tire[m.mu_index])[0]
    hold = nmpc.weight_hold * (sM_nominal / sM) ** 2
    H_u[0, 0] += 2 * hold
    g_u[0] += 2 * hold * (u[0] - u_last)
    w = nmpc.weight_slack
    H = ca.blockcat([[H_u, ca.SX.zeros(N, 1)], [ca.SX.zeros(1, N), ca.SX(2 * w)]])
    g = ca.vertcat(g_u, w)
    bound = -(1 - nmpc.slip_margin) * sM * (1 + widen)
    v_tol = V_TOLERANCE * m.scenario["v_ref"]
    A = ca.vertcat(
        ca.horzcat(J_slip / sM, ca.SX.ones(N, 1)),
        ca.horzcat(ca.jacobian(speeds, u) / v_tol, ca.SX.ones(N, 1)),
    )
    lba = ca.vertcat((bound - slips) / sM, -speeds / v_tol)
    lbx = ca.vertcat(U_MIN - u, 0.0)
    ubx = ca.vertcat(1 - u, SLACK_MAX)
    return ca.Function(
        "nmpc_qp_data",
        [z, u, u_last, par],
        [H, g, A, lba, lbx, ubx],
        ["z", "ubar", "u_last", "par"],
        ["H", "g", "A", "lba", "lbx", "ubx"],
        {"cse": True},
    )

"""The NMPC's pieces (ocp.control): the friction estimator, the interior-point QP and the
generated per-sample step against the same Function in CasADi's VM."""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from ocp.control.formulation import (
    estimator_function,
    initial_estimate,
    kernel_layout,
    qp_data_function,
    shift_matrix,
)
from ocp.control.kernel import compiled_step
from ocp.control.loop import Controller
from ocp.control.options import EstimatorOptions, NmpcOptions
from ocp.control.plant import Plant, measure
from ocp.control.qp import solve_dense_qp
from ocp.control.step import step_function
from ocp.problems.braking.problem import BrakingProblem, free_rolling_state
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.sets import paper_quarter_car
from tmeasy_sym.params.tires import load_tire


@pytest.fixture(scope="module")
def case():
    tire, car = load_tire("paper"), paper_quarter_car()
    return BrakingProblem(v0=20.0, slope_deg=0.0, TBmax=2000.0), tire, car


def _par(problem, tire, car, noise=0.0):
    scenario = {"TBmax": problem.TBmax, "alpha": problem.alpha, "v_ref": problem.v0,
                "x_ref": 25.0, "noise": noise}  # fmt: skip
    return kernel_layout(tire).pack(scenario=scenario, tire=tire, car=car)


@pytest.mark.parametrize("mu_road", [0.5, 0.3])
def test_estimator_converges_to_the_road_friction(case, mu_road):
    """A synthetic run on a road of known mu, the brake at a constant capacity that takes
    the slip beyond the peak (where the force depends on mu): the EKF started at the
    nominal mu = 1 settles on the road's mu."""
    problem, tire, car = case
    options, est = NmpcOptions(), EstimatorOptions()
    road = replace(tire, mu=mu_road)
    plant = Plant(road, car, None, 0.0, options.sample_s)
    ekf = estimator_function(tire, options, est)
    par = _par(problem, tire, car)
    x = free_rolling_state(problem, tire, car)
    z = initial_estimate(x, 1.0)
    P = np.diag([1e-6, 1e-6, 1e-6, 1e-10, est.mu_sigma0**2]).ravel()
    cap = 0.0
    for _ in range(100):  # 0.2 s
        z, P = (np.array(v).ravel() for v in ekf(x, cap, z, P, par))
        cap = 1500.0
        x = plant.step(x, cap)
    assert z[4] == pytest.approx(mu_road, abs=0.01)
    assert P.reshape(5, 5)[4, 4] < 0.25 * est.mu_sigma0**2  # the standard deviation halved


def test_estimator_keeps_mu_where_the_force_does_not_depend_on_it(case):
    """Free rolling (no slip): mu is not observable and the estimate stays at its prior."""
    problem, tire, car = case
    options, est = NmpcOptions(), EstimatorOptions()
    plant = Plant(replace(tire, mu=0.4), car, None, 0.0, options.sample_s)
    ekf = estimator_function(tire, options, est)
    par = _par(problem, tire, car)
    x = free_rolling_state(problem, tire, car)
    z, P = initial_estimate(x, 1.0), np.diag([1e-6, 1e-6, 1e-6, 1e-10, 0.09]).ravel()
    for _ in range(50):
        z, P = (np.array(v).ravel() for v in ekf(x, 0.0, z, P, par))
        x = plant.step(x, 0.0)
    assert z[4] == pytest.approx(1.0, abs=1e-3)


def test_interior_point_qp_matches_qrqp_on_a_well_conditioned_qp():
    rng = np.random.default_rng(3)
    n, m = 6, 5
    L = rng.normal(size=(n, n))
    H, g = L @ L.T + n * np.eye(n), rng.normal(size=n)
    A, b = rng.normal(size=(m, n)), rng.normal(size=m) - 1.0
    lower, upper = -np.ones(n), np.ones(n)
    shapes = {"H": (n, n), "g": (n, 1), "A": (m, n), "b": (m, 1), "l": (n, 1), "u": (n, 1)}
    syms = [ca.SX.sym(k, *s) for k, s in shapes.items()]
    x, gap = solve_dense_qp(*syms, iterations=15)
    ours, gap = (
        np.array(v).ravel() for v in ca.Function("f", syms, [x, gap])(H, g, A, b, lower, upper)
    )
    quiet = {"print_iter": False, "print_header": False, "print_info": False}
    qp = ca.conic("q", "qrqp", {"h": ca.DM(H).sparsity(), "a": ca.DM(A).sparsity()}, quiet)
    ref = np.array(qp(h=H, g=g, a=A, lba=b, uba=np.inf, lbx=lower, ubx=upper)["x"]).ravel()
    assert gap[0] < 1e-8
    np.testing.assert_allclose(ours, ref, atol=1e-7)


def test_shift_moves_the_previous_solution_by_one_sample():
    S = shift_matrix(NmpcOptions(sample_s=0.002, horizon_s=0.02, nodes=4))
    # intervals 2, 6, 6, 6 ms: the new first (1..3 ms) lies in the old second, the new
    # second (5..11 ms) in the old second, then the third and the last.
    np.testing.assert_array_equal(S @ np.arange(4.0), [1.0, 1.0, 2.0, 3.0])


def test_generated_step_agrees_with_the_python_step(case):
    """The generated C of the per-sample Function and the Function in CasADi's VM, along a
    few samples of a stop (warm starts, estimator and the QP all active): equal to 1e-10."""
    problem, tire, car = case
    # the mesh of tests/integration/test_abs.py and notebook 09: one compile serves them all
    options = NmpcOptions(nodes=5, horizon_s=0.04)
    F = step_function(tire, options, EstimatorOptions())
    compiled = compiled_step(F)
    law = Controller(problem, tire, car, options, EstimatorOptions(), 0.0, compiled=False)
    plant = Plant(replace(tire, mu=0.6), car, None, 0.0, options.sample_s)
    x = free_rolling_state(problem, tire, car)
    checked = 0
    for k in range(40):
        args = (x, law.capacity, initial_estimate(x, law.mu0) if law.z is None else law.z, law.P,
                law.u, law.par)  # fmt: skip
        if k % 8 == 0:
            vm = [np.array(v).ravel() for v in F(*args)]
            c = compiled(*args)
            for a, b in zip(vm, c, strict=True):
                np.testing.assert_allclose(b, a, rtol=1e-10, atol=1e-10)
            checked += 1
        cap, _ = law(x)
        x = plant.step(x, cap)
    assert checked == 5 and law.capacity > 0


def test_trust_term_is_the_slip_rows_gram_matrix(case):
    """weight_trust adds 2*w*J'J to the QP's Hessian, J the slip rows of A (the slips'
    Jacobian in u over sxM_est): mid-stop, where the bound is not widened, exactly that;
    near the stand-still, where the bound is widened, it fades by (1 + widen)^2."""
    problem, tire, car = case
    par = _par(problem, tire, car)
    x = free_rolling_state(problem, tire, car)
    ubar = np.full(5, 0.4)
    mesh = {"nodes": 5, "horizon_s": 0.04}
    w = NmpcOptions().weight_trust
    assert w > 0
    on = qp_data_function(tire, NmpcOptions(**mesh))
    off = qp_data_function(tire, NmpcOptions(**mesh, weight_trust=0.0))
    for v, faded in ((15.0, False), (0.3, True)):
        z = np.append(x * np.array([1.0, v / x[1], v / x[1], 1.0]), 1.0)
        H, _, A, *_ = (np.array(m) for m in on(z, ubar, 0.4, par))
        H0, _, A0, *_ = (np.array(m) for m in off(z, ubar, 0.4, par))
        np.testing.assert_array_equal(A, A0)
        J = A[:5, :5]
        gram = 2 * w * J.T @ J
        assert np.linalg.norm(gram) > 1e-3
        if faded:
            assert np.linalg.norm(H - H0) < 1e-2 * np.linalg.norm(gram)
        else:
            np.testing.assert_allclose(
                H - H0, np.pad(gram, ((0, 1), (0, 1))), rtol=1e-9, atol=1e-12
            )


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"nodes": 1}, "nodes"),
        ({"sample_s": 0.0}, "sample_s"),
        ({"horizon_s": 0.002}, "horizon_s"),
        ({"slip_margin": 1.0}, "slip_margin"),
        ({"weight_trust": -0.1}, "weight_trust"),
    ],
)
def test_options_refuse_bad_values(kwargs, field):
    with pytest.raises(ParameterError, match=field):
        NmpcOptions(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"mu_fall_max": 1.0}, "mu_fall_max"),
        ({"mu_fall_max": float("nan")}, "mu_fall_max"),
        ({"jump_window": -1}, "jump_window"),
        ({"jump_window": 2.5}, "jump_window"),
    ],
)
def test_estimator_options_refuse_bad_values(kwargs, field):
    with pytest.raises(ParameterError, match=field):
        EstimatorOptions(**kwargs)


def _settled_ekf(problem, tire, car, est, mu_road, samples=100, cap=1500.0):
    """The EKF and the plant after ``samples`` at a capacity beyond the peak on mu_road."""
    options = NmpcOptions()
    plant = Plant(replace(tire, mu=mu_road), car, None, 0.0, options.sample_s)
    ekf = estimator_function(tire, options, est)
    par = _par(problem, tire, car)
    x = free_rolling_state(problem, tire, car)
    z = initial_estimate(x, mu_road)
    P = np.diag([1e-6, 1e-6, 1e-6, 1e-10, 1e-4]).ravel()
    for _ in range(samples):
        z, P = (np.array(v).ravel() for v in ekf(x, cap, z, P, par))
        x = plant.step(x, cap)
    return ekf, par, options, x, z, P


def _samples_to_follow_a_drop(case, est):
    problem, tire, car = case
    ekf, par, options, x, z, P = _settled_ekf(problem, tire, car, est, 1.0)
    low = Plant(replace(tire, mu=0.3), car, None, 0.0, options.sample_s)
    for k in range(200):
        x = low.step(x, 1500.0)
        z, P = (np.array(v).ravel() for v in ekf(x, 1500.0, z, P, par))
        if abs(z[4] - 0.3) < 0.05:
            return k + 1
    return None


def test_jump_test_follows_a_drop_of_the_road_at_once(case):
    """Braking beyond the peak on mu = 1, the road drops to 0.3: the innovation test opens
    mu's variance and the estimate is within 0.05 of 0.3 in a few samples; without the
    test (jump_sigma = 0) the slow walk takes several times as long."""
    fast = _samples_to_follow_a_drop(case, EstimatorOptions())
    slow = _samples_to_follow_a_drop(case, EstimatorOptions(jump_sigma=0.0))
    assert fast is not None and fast <= 10
    assert slow is None or slow >= 3 * fast


def test_estimate_steady_under_measurement_noise(case):
    """Noise of 2 % of each state's scale on a constant road (mu = 0.5, the slip beyond
    the peak): the estimate's scatter over 0.4 s is below 0.01 with the defaults; the
    fast walk of before (mu_walk = 2, no jump test) scatters it by several times that."""
    problem, tire, car = case
    options = NmpcOptions()
    par = _par(problem, tire, car, noise=0.02)
    scale = Controller(problem, tire, car, options, EstimatorOptions(), 0.02, False).scale
    spread = {}
    for name, est in (
        ("new", EstimatorOptions()),
        ("old", EstimatorOptions(mu_walk=2.0, jump_sigma=0.0, force_floor=False)),
    ):
        rng = np.random.default_rng(3)
        plant = Plant(replace(tire, mu=0.5), car, None, 0.0, options.sample_s)
        ekf = estimator_function(tire, options, est)
        x = free_rolling_state(problem, tire, car)
        z, P = initial_estimate(x, 0.5), np.diag([*(0.02 * scale) ** 2, 1e-4]).ravel()
        mus = []
        for k in range(300):
            y = x + 0.02 * scale * rng.standard_normal(4)
            z, P = (np.array(v).ravel() for v in ekf(y, 800.0, z, P, par))
            x = plant.step(x, 800.0)
            if k >= 100:
                mus.append(z[4])
        spread[name] = np.std(mus)
    assert spread["new"] < 0.01
    assert spread["old"] > 3 * spread["new"]


def test_force_floor_lifts_an_estimate_below_what_the_tire_transmits(case):
    """An estimate fallen to mu_min while the tire carries about 0.27 of FxM(1) (250 N m
    on mu = 0.3): two samples with the floor bring it within 0.03 of the road's mu;
    without the floor it is still more than 0.05 below."""
    problem, tire, car = case
    lifted = {}
    for floor in (True, False):
        est = EstimatorOptions(force_floor=floor)
        ekf, par, _, x, z, P = _settled_ekf(problem, tire, car, est, 0.3, cap=250.0)
        z[4] = est.mu_min
        for _ in range(2):
            z, P = (np.array(v).ravel() for v in ekf(x, 250.0, z, P, par))
        lifted[floor] = z[4]
    assert lifted[True] == pytest.approx(0.3, abs=0.03)
    assert lifted[False] < 0.25


def test_a_locked_wheel_is_linearized_at_the_released_brake(case):
    """While the brake holds the wheel of a sliding car (the slip beyond the bound), the
    RTI's point is the released brake (every u_k = U_MIN); a rolling wheel (the brake
    slipping) and the car at rest keep their plans."""
    from ocp.control.formulation import U_MIN
    from ocp.control.step import held_linearization

    problem, tire, car = case
    options = NmpcOptions(nodes=5, horizon_s=0.04)
    par = _par(problem, tire, car)
    z_s, ubar_s = ca.SX.sym("z", 5), ca.SX.sym("ubar", 5)
    lin = ca.Function("lin", [z_s, ubar_s], [held_linearization(tire, options, z_s, ubar_s, par)])
    ubar = np.array([0.8, 0.8, 0.6, 0.9, 0.8])
    xe = 3000.0 / tire.cx  # the tire deflected by a force near its sliding force
    locked = np.array([10.0, 10.0, 0.0, -xe, 1.0])
    np.testing.assert_array_equal(np.array(lin(locked, ubar)).ravel(), np.full(5, U_MIN))
    rolling = np.array([10.0, 10.0, 9.5 / car.r, -xe, 1.0])
    np.testing.assert_array_equal(np.array(lin(rolling, ubar)).ravel(), ubar)
    rest = np.array([10.0, 0.0, 0.0, 0.0, 1.0])
    np.testing.assert_array_equal(np.array(lin(rest, ubar)).ravel(), ubar)
    # the same lock at the end of a stop (0.1 m/s: the bound widened) keeps its plan
    ending = np.array([10.0, 0.1, 0.0, -xe, 1.0])
    np.testing.assert_array_equal(np.array(lin(ending, ubar)).ravel(), ubar)


def test_one_sample_lowers_the_estimate_by_at_most_mu_fall_max():
    """The hmmwv tire rolling free on mu = 0.3 with noise 0.02 (``--seed 3``, a first
    measurement 2.5 standard deviations off): the filter started from it blames the
    start's wrong slip on mu.  Limited to a fall of 1.5 per sample the estimate stays
    above 0.15; without the limit it falls to mu_min at once and stays below 0.1 (free
    rolling shows nothing of mu): the hmmwv stop on mu = 0.3 was 1.34 times the optimum."""
    tire, car = replace(load_tire("hmmwv"), mu=0.3), paper_quarter_car()
    problem = BrakingProblem(v0=20.0, slope_deg=0.0, TBmax=2000.0)
    options = NmpcOptions()
    # the loop's scales, start covariance and parameters (none depends on mu_fall_max)
    law = Controller(problem, tire, car, options, EstimatorOptions(), 0.02, compiled=False)
    lowest = {}
    for limit in (EstimatorOptions().mu_fall_max, float("inf")):
        est = EstimatorOptions(mu_fall_max=limit)
        ekf = estimator_function(tire, options, est)
        plant = Plant(tire, car, None, 0.0, options.sample_s)
        x = free_rolling_state(problem, tire, car)
        rng = np.random.default_rng(3)
        z, P = initial_estimate(measure(x, law.scale, 0.02, rng), 0.3), law.P
        mus = []
        for _ in range(50):
            y = measure(x, law.scale, 0.02, rng)
            z, P = (np.array(v).ravel() for v in ekf(y, 0.0, z, P, law.par))
            x = plant.step(x, 0.0)
            mus.append(z[4])
        lowest[limit] = min(mus)
    assert lowest[1.5] > 0.15
    assert lowest[float("inf")] < 0.1


def test_drift_test_sees_a_change_no_single_sample_shows(case):
    """Braking below the peak on mu = 0.5 with noise 0.02: pure noise opens mu's variance
    in none of 200 samples.  A tire deflected by 1.25 standard deviations more than the
    estimate explains (as after a rise of the road, where each sample's innovation is
    about one standard deviation off): the drift test (``jump_window``) opens mu's
    variance within 100 samples (62) and the estimate rises; the single-sample test
    alone does not in 200."""
    problem, tire, car = case
    options = NmpcOptions()
    cap = 0.4 * tire.characteristic_at("x", car.m * car.g)[1] * car.r  # 0.8 of the peak
    scale = Controller(problem, tire, car, options, EstimatorOptions(), 0.02, False).scale
    par = _par(problem, tire, car, noise=0.02)
    opened = {}
    for window, offset in ((25, -0.025), (0, -0.025)):
        est = EstimatorOptions(jump_window=window)
        ekf = estimator_function(tire, options, est)
        plant = Plant(replace(tire, mu=0.5), car, None, 0.0, options.sample_s)
        x = free_rolling_state(problem, tire, car)
        rng = np.random.default_rng(1)
        z, P = initial_estimate(x, 0.5), np.diag([*(0.02 * scale) ** 2, 1e-4]).ravel()
        for phase in (0.0, offset):  # noise alone, then the deflection's offset
            first = None
            for k in range(200):
                before = P[24]
                y = measure(x, scale, 0.02, rng) + np.array([0, 0, 0, phase * scale[3]])
                z, P = (np.array(v).ravel() for v in ekf(y, cap, z, P, par))
                x = plant.step(x, cap)
                if first is None and P[24] > 10 * before:
                    first = k
            opened[window, offset, phase] = (first, z[4])
    assert all(opened[w, o, 0.0][0] is None for w, o, _ in opened)
    first, mu = opened[25, -0.025, -0.025]
    assert first is not None and first < 100 and mu > 0.6
    first, mu = opened[0, -0.025, -0.025]
    assert first is None and mu < 0.52

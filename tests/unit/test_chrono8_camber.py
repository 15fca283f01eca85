"""convention="chrono8" with camber, the low-speed clamp and Chrono's spring (issue 26).

Against the independent transcription tests/chrono8_reference.py (``applied``,
``steady_applied``): the camber bore slip in the generalized slip, no camber
side force in the applied Fy, the bore torque in Mz with its lag, Chrono's Mx,
the low-speed clamp, Chrono's vertical spring and its 5 deg camber limit.  The
tires are taken with eps_s = eps_v = 0 (exact norms, |x| and clamp) so that
both sides compute the same function; the smoothing is tested on its own.
"""

from __future__ import annotations

import dataclasses
import json
import math

import casadi as ca
import numpy as np
import pytest

from tests import chrono8_reference as ref
from tests.conftest import central_difference_jacobian
from tests.unit.test_chrono8 import rk4  # the same scheme on both sides
from tmeasy_sym.cli.main import main
from tmeasy_sym.model import chrono8
from tmeasy_sym.model.functions import (
    chrono8_tire_function,
    steady_moment_function,
    tire_vector,
)
from tmeasy_sym.model.moments import static_deflection
from tmeasy_sym.params.layout import TireValues
from tmeasy_sym.params.tires import load_tire
from tmeasy_sym.road.normal_force import nominal_deflection, static_normal_force

RTOL = 1e-9
QUANTITIES = ("Fx", "Fy", "Mz", "Mx")


def chrono_tire(**changes):
    """hmmwv under chrono8, exact, with a progressive spring (cz2 > cz1: Chrono's law differs)."""
    base = load_tire("hmmwv")
    values = dict(convention="chrono8", eps_s=0.0, eps_v=0.0, vN=0.01, cz2=1.15 * base.cz1)
    return dataclasses.replace(base, **{**values, **changes})


def steady_grid(tire, slips, loads, cambers_deg, speeds):
    """(model, reference, reference deflection forces) on the grid, rows of QUANTITIES."""
    points, expected, deflection = [], [], []
    for q in loads:
        Fz = q * tire.FzN
        hx, hy = ref.normalizing_factors(tire, Fz)
        for gamma in np.radians(cambers_deg):
            for v in speeds:
                for sx in slips:
                    for sy in slips:
                        points.append((sx / hx, sy / hy, Fz, gamma, v, 1.0))
                        r = ref.steady_applied(tire, sx, sy, Fz, gamma, v)
                        expected.append([getattr(r, k) for k in QUANTITIES])
                        deflection.append((r.Fx_dyn, r.Fy_dyn, r.sb))
    X = np.array(points).T
    out = steady_moment_function(tire).map(X.shape[1])(*X, tire_vector(tire))
    model = np.array([np.array(o).ravel() for o in out[: len(QUANTITIES)]]).T
    return model, np.array(expected), np.array(deflection)


def test_steady_forces_and_moments_agree_with_chrono8_on_the_grid():
    """17 x 17 slips in [-1, 1] x 5 loads (0.3..2.5 FzN) x 5 cambers x 3 rolling speeds."""
    tire = chrono_tire(mu=0.7 * load_tire("hmmwv").mu0)
    model, expected, deflection = steady_grid(
        tire,
        np.linspace(-1.0, 1.0, 17),
        np.linspace(0.3, 2.5, 5),
        np.linspace(-5.0, 5.0, 5),
        (0.5, 2.0, 20.0),
    )
    scale = np.max(np.abs(expected), axis=0)  # each quantity's own size on the grid
    errors = np.max(np.abs(model - expected), axis=0) / scale
    assert np.all(errors <= RTOL), dict(zip(QUANTITIES, errors, strict=True))
    # the grid exercises what it is for: the clamp acts, the camber bore slip is large
    clamped = np.abs(expected[:, :2] - deflection[:, :2]) > 1e-6 * scale[:2]
    assert clamped[:, 0].sum() > 50 and clamped[:, 1].sum() > 50
    assert np.max(np.abs(deflection[:, 2])) > 0.015  # sB at 5 deg, 0.3 FzN: 0.0197


def test_camber_beyond_the_limit_acts_as_the_limit():
    tire = chrono_tire()
    F, p = steady_moment_function(tire), tire_vector(tire)
    for sign in (1.0, -1.0):
        at_limit = [float(v) for v in F(0.02, -0.03, tire.FzN, sign * math.radians(5), 20, 1, p)]
        beyond = [float(v) for v in F(0.02, -0.03, tire.FzN, sign * math.radians(9), 20, 1, p)]
        assert beyond == at_limit
        r = ref.steady_applied(tire, 0.02 * 0.5, -0.03, tire.FzN, sign * math.radians(9), 20)
        r5 = ref.steady_applied(tire, 0.02 * 0.5, -0.03, tire.FzN, sign * math.radians(5), 20)
        assert (r.Fy, r.Mz, r.Mx) == (r5.Fy, r5.Mz, r5.Mx)


def test_no_camber_side_force_and_bore_torque_in_mz():
    """Pure camber, free rolling: Chrono applies no side force; Mz is the bore torque."""
    tire = chrono_tire()
    F, p = steady_moment_function(tire), tire_vector(tire)
    out = [float(v) for v in F(0, 0, tire.FzN, 0.05, 20, 1, p)]
    r = ref.steady_applied(tire, 0.0, 0.0, tire.FzN, 0.05, 20)
    assert out[1] == 0.0 and r.Fy == 0.0
    assert out[2] == pytest.approx(r.Mb, rel=1e-12) and r.Mb < 0  # about -en, against the lean


def test_chrono8_spring_and_deflection():
    tire = chrono_tire()
    tv = TireValues.numeric(tire)
    for depth in (1e-4, 0.01, 0.03, 0.06):
        assert float(static_normal_force(tv, depth)) == pytest.approx(
            ref.spring_force(tire, depth), rel=1e-13
        )
    for q in (0.3, 1.0, 2.5):
        assert float(static_deflection(tv, q * tire.FzN)) == pytest.approx(
            ref.depth_at(tire, q * tire.FzN), rel=1e-12
        )
    assert float(nominal_deflection(tv)) == pytest.approx(ref.depth_at(tire, tire.FzN), rel=1e-12)
    # the paper's convention keeps Rill's a1*dz + a2*dz^2
    paper = TireValues.numeric(dataclasses.replace(tire, convention="paper"))
    a1, a2 = ref.spring_coefficients(tire)
    d = 0.03
    rill = 1000 * (a1 + a2 * d) * d
    assert float(static_normal_force(paper, d)) == pytest.approx(rill, rel=1e-13)


def test_smoothed_clamp_is_bounded_and_exact_away_from_the_limits():
    F_max, eps = 1000.0, 1e-4
    d = eps * F_max
    F = ca.SX.sym("F")
    clamp = ca.Function("c", [F], [chrono8.smooth_clamp(F, F_max, eps)])
    slope = ca.Function("dc", [F], [ca.jacobian(chrono8.smooth_clamp(F, F_max, eps), F)])
    values = np.linspace(F_max - 2 * d, F_max + 2 * d, 2001)
    smooth = np.array(clamp(values.reshape(1, -1))).ravel()
    exact = np.clip(values, -F_max, F_max)
    assert np.max(np.abs(smooth - exact)) <= chrono8.CLAMP_MAX_ERROR * d * (1 + 1e-9)
    assert np.max(np.abs(smooth - exact)) >= 0.99 * chrono8.CLAMP_MAX_ERROR * d
    far = np.abs(np.abs(values) - F_max) >= d
    assert np.array_equal(smooth[far], exact[far])
    assert float(clamp(-values[0])) == -float(clamp(values[0]))  # odd
    grad = np.array(slope(values.reshape(1, -1))).ravel()
    assert np.all((grad >= 0) & (grad <= 1)) and np.max(np.abs(np.diff(grad))) < 0.01


def test_low_speed_blend_matches_chrono_sine_step():
    tire = chrono_tire()
    tv = TireValues.numeric(tire)
    Fx_max, _ = (float(v) for v in chrono8.clamp_limits(tv))
    assert (Fx_max, Fx_max) == pytest.approx(ref.struct_limits(tire)[0:1] * 2, rel=1e-15)
    for vs in (0.0, 0.5, 1.0, 1.1, 1.25, 1.4, 1.5, 3.0, -1.2):
        for F in (0.5 * Fx_max, 1.3 * Fx_max, -2.0 * Fx_max):
            a = float(chrono8.low_speed_force(tv, F, vs, Fx_max))
            assert a == pytest.approx(ref.low_speed_force(F, vs, Fx_max), rel=1e-14)


def random_states(tire, rng, n):
    for _ in range(n):
        rD = 0.4 + 0.1 * rng.uniform()
        Omega = rng.choice([0.0, 1e-3, rng.uniform(-60, 60), rng.uniform(-4, 4)])
        vx = rD * Omega * (1 + rng.uniform(-0.6, 0.6)) + rng.choice([0.0, rng.uniform(-2, 2)])
        yield dict(
            vx=vx,
            vy=rng.choice([0.0, rng.uniform(-3, 3), rng.uniform(-1, 1)]),
            Omega=Omega,
            Fz=tire.FzN * rng.uniform(0.3, 2.5),
            xe=rng.uniform(-0.08, 0.08),
            ye=rng.uniform(-0.08, 0.08),
            Mb_dyn=rng.uniform(-300, 300),
            gamma=math.radians(rng.uniform(-7, 7)),
            rD=rD,
        )


def test_dynamic_function_agrees_with_chrono8_at_random_states():
    tire = chrono_tire()
    F, p = chrono8_tire_function(tire), tire_vector(tire)
    names = ("Fx", "Fy", "Mz", "Mx", "dxe", "dye", "dMb")
    rows = []
    for point in random_states(tire, np.random.default_rng(26), 400):
        out = F(**point, p=p)
        r = ref.applied(tire, *point.values())
        rows.append([(float(out[k]), getattr(r, k)) for k in names])
    values = np.array(rows)  # point, quantity, (model, reference)
    scale = np.max(np.abs(values[:, :, 1]), axis=0)
    errors = np.max(np.abs(values[:, :, 0] - values[:, :, 1]), axis=0) / scale
    assert np.all(errors <= RTOL), dict(zip(names, errors, strict=True))


def test_dynamic_function_jacobian_matches_finite_differences():
    tire = dataclasses.replace(chrono_tire(), eps_s=1e-4, eps_v=1e-3)  # the smooth model
    F = chrono8_tire_function(tire)
    inputs = F.name_in()[:-1]
    x = ca.MX.sym("x", len(inputs))
    y = ca.vertcat(*F(*ca.vertsplit(x), tire_vector(tire))[:8])
    G = ca.Function("G", [x], [y, ca.jacobian(y, x)])
    checked = 0
    for point in random_states(tire, np.random.default_rng(5), 40):
        if abs(point["Omega"]) < 0.5 or abs(abs(point["gamma"]) - chrono8.GAMMA_LIMIT) < 0.01:
            continue  # away from the kinks: |rD*Omega| smoothing, the camber limit
        z = np.array(list(point.values()))
        exact = np.array(G(z)[1])
        approx = central_difference_jacobian(
            lambda v: np.array(G(v)[0]).ravel(), z, 1e-6 * np.maximum(np.abs(z), 1e-2)
        )
        scale = np.max(np.abs(exact), axis=1, keepdims=True)
        assert np.all(np.abs(exact - approx) <= 1e-5 * (np.abs(exact) + 1e-3 * scale + 1e-9))
        checked += 1
    assert checked >= 15


def maneuver(t: float, Omega: float) -> tuple[float, float, float]:
    """(brake torque [N m], lateral velocity [m/s], camber [rad]) of a steering, braking run.

    Camber and lateral velocity swing over the first 0.8 s; the brake comes on at 0.4 s.
    """
    ramp = min(max(t - 0.4, 0.0) / 0.1, 1.0)
    steer = math.sin(math.pi * min(t / 0.8, 1.0))
    camber = math.radians(4.0) * min(t / 0.1, 1.0)
    return -4000.0 * ramp * math.tanh(Omega / 0.5), 1.2 * steer, camber


def test_braking_and_steering_run_with_camber_agrees_with_chrono8():
    """A wheel of 900 kg braking from 15 m/s while its lateral slip and camber swing, RK4."""
    tire = chrono_tire()
    m, Theta, r = 900.0, 1.8, 0.45
    Fn = m * 9.81
    F, p = chrono8_tire_function(tire), tire_vector(tire)

    def wheel(x, t, forces):
        v, Omega, *_ = x
        TB, vy, gamma = maneuver(t, Omega)
        Fx, dxe, dye, dMb = forces(v, vy, Omega, gamma)
        return np.array([Fx / m, (TB - r * Fx) / Theta, dxe, dye, dMb])

    def model(t, x):
        def forces(v, vy, Omega, gamma):
            out = F(v, vy, Omega, Fn, x[2], x[3], x[4], gamma, r, p)
            return float(out[0]), float(out[5]), float(out[6]), float(out[7])

        return wheel(x, t, forces)

    def chrono(t, x):
        def forces(v, vy, Omega, gamma):
            a = ref.applied(tire, v, vy, Omega, Fn, x[2], x[3], x[4], gamma, r)
            return a.Fx, a.dxe, a.dye, a.dMb

        return wheel(x, t, forces)

    x0 = [15.0, 15.0 / r, 0.0, 0.0, 0.0]
    a, b = rk4(model, x0, 5e-4, 2400), rk4(chrono, x0, 5e-4, 2400)
    # the run brakes hard, the slip velocity crosses the clamp's band, the bore torque builds
    assert b[-1, 0] < 12.0 and np.max(np.abs(b[:, 1] * r - b[:, 0])) > 1.5
    assert np.max(np.abs(b[:, 4])) > 50.0
    span = np.max(b, axis=0) - np.min(b, axis=0)  # each state's range over the run
    assert np.max(np.abs(a - b) / span) <= 1e-12


def test_cli_forces_with_camber_is_chrono8(capsys):
    argv = ["--tire", "hmmwv", "--sx", "0", "--sy", "-0.01", "--fz", "17125.65"]
    assert main(["forces", *argv, "--camber-deg", "5", "--convention", "chrono8", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    # the CLI's steady rolling neglects vN against rD*|Omega|
    tire = dataclasses.replace(load_tire("hmmwv"), convention="chrono8", vN=1e-12)
    r = ref.steady_applied(tire, 0.0, -0.01, 17125.65, math.radians(5), 20.0)
    assert out["Fy_camber_N"] == 0.0
    for key, expected in (("Fy_N", r.Fy), ("Mz_Nm", r.Mz), ("Mx_Nm", r.Mx)):
        assert out[key] == pytest.approx(expected, rel=1e-9), key
    # the paper's convention keeps its camber side force in Fy_N
    assert main(["forces", *argv, "--camber-deg", "5", "--json"]) == 0
    paper = json.loads(capsys.readouterr().out)
    assert paper["Fy_camber_N"] < -100.0

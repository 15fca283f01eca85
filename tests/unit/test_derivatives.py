"""Symbolic Jacobians against central finite differences, and finite values
and derivatives at every singular point of the model."""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from tests.conftest import central_difference_jacobian, jacobian_function
from tmeasy_sym.model.functions import (
    car_vector,
    quarter_car_function,
    tire_function,
    tire_vector,
)

TIRE_ARGS = ["vx", "vy", "Omega", "Fz", "xe", "ye", "rD", "p"]


def kink_distance(tire, out, Fz, rD_Omega):
    """Relative distance of a point to the documented kinks of the tire model:
    s at the combined sM and sS of its direction, s at eps_s, |rD*Omega| at eps_v."""
    s, sxN, syN = (float(out[k]) for k in ("s", "sxN", "syN"))
    if tire.has_axis("y"):
        x, y = tire.characteristic_at("x", Fz), tire.characteristic_at("y", Fz)
        rx, ry = x[1] / x[0], y[1] / y[0]
        hx = x[2] / (x[2] + y[2]) + rx / (rx + ry)
        hy = 2 - hx
        c2 = sxN**2 / max(sxN**2 + syN**2, 1e-300)
        sM = np.sqrt((x[2] / hx) ** 2 * c2 + (y[2] / hy) ** 2 * (1 - c2))
        sS = np.sqrt((x[4] / hx) ** 2 * c2 + (y[4] / hy) ** 2 * (1 - c2))
    else:
        sM, sS = tire.sxM, tire.sxS
    d = [abs(s - k) / k for k in (sM, sS, tire.eps_s)]
    d.append(abs(abs(rD_Omega) - tire.eps_v) / tire.eps_v)
    return min(d)


def random_tire_points(tire, rng, n, near_standstill):
    scale = 0.01 if near_standstill else 1.0
    for _ in range(n):
        yield {
            "vx": rng.uniform(-30, 30) * scale,
            "vy": rng.uniform(-3, 3) * scale,
            "Omega": rng.uniform(-100, 100) * scale * (0.5 if near_standstill else 1.0),
            "Fz": rng.uniform(0.4, 1.9) * tire.FzN,
            "xe": rng.uniform(-0.02, 0.02),
            "ye": rng.uniform(-0.02, 0.02),
            "rD": rng.uniform(0.28, 0.47),
        }


def _mapped_values(J, columns: int):
    """J's "y" alone (its Jacobian left out), mapped over ``columns`` points: one
    call evaluates every point of the differences (:func:`check_jacobian`)."""
    inputs = J.mx_in()
    y = ca.Function("y", inputs, [J.call(inputs)[0]], J.name_in(), ["y"])
    return y.map(columns)


def check_jacobian(J, point, wrt_slices, x, steps, rtol):
    Y = _mapped_values(J, 4 * x.size)

    def f(Z):
        args = {k: np.atleast_1d(v) for k, v in point.items()}
        args.update({k: Z[s, :] for k, s in wrt_slices.items()})
        return np.array(Y(**args)["y"])

    exact = np.array(J(**point)["J"])
    approx = central_difference_jacobian(f, x, steps, batch=True)
    scale = np.maximum(np.abs(exact), np.abs(approx)).max(axis=1, keepdims=True)
    err = np.abs(exact - approx)
    assert np.all(err <= rtol * (np.abs(exact) + 1e-3 * scale + 1e-300)), np.max(
        err / (np.abs(exact) + 1e-3 * scale + 1e-300)
    )


@pytest.mark.parametrize("which", ["paper", "hmmwv"])
@pytest.mark.parametrize("near_standstill", [False, True])
def test_tire_jacobian_matches_finite_differences(which, near_standstill, tire, hmmwv):
    tire = tire if which == "paper" else hmmwv
    F = tire_function(tire)
    J = jacobian_function(F, TIRE_ARGS, TIRE_ARGS)
    p = tire_vector(tire)
    rng = np.random.default_rng(11 if near_standstill else 3)
    checked = 0
    for point in random_tire_points(tire, rng, 60, near_standstill):
        out = F(**point, p=p)
        if kink_distance(tire, out, point["Fz"], point["Omega"] * point["rD"]) < 1e-3:
            continue
        x = np.array([point[k] for k in TIRE_ARGS[:-1]] + list(p))
        steps = 1e-4 * np.maximum(np.abs(x), 1e-3)
        slices = {k: slice(i, i + 1) for i, k in enumerate(TIRE_ARGS[:-1])}
        slices["p"] = slice(len(TIRE_ARGS) - 1, None)
        check_jacobian(J, {**point, "p": p}, slices, x, steps, rtol=1e-6)
        checked += 1
    assert checked >= 40


@pytest.mark.parametrize("near_standstill", [False, True])
def test_quarter_car_jacobian_matches_finite_differences(near_standstill, tire, car):
    F = quarter_car_function(tire)
    names = ["state", "TD", "TBmax", "alpha", "p_tire", "p_car"]
    J = jacobian_function(F, names, names)
    p_tire, p_car = tire_vector(tire), car_vector(car)
    rng = np.random.default_rng(5 if near_standstill else 8)
    scale = 0.01 if near_standstill else 1.0
    checked = 0
    for _ in range(60):
        state = np.array(
            [
                rng.uniform(-10, 40),
                rng.uniform(-20, 20) * scale,
                rng.uniform(-70, 70) * scale,
                rng.uniform(-0.02, 0.02),
            ]
        )
        TD, TBmax, alpha = rng.uniform(0, 900), rng.uniform(0, 2000), rng.uniform(-0.3, 0.3)
        out = F(state, TD, TBmax, alpha, p_tire, p_car)
        Fx = float(out[1])
        holding = -(TD - car.r * Fx) - car.dN * state[2]
        slip = {"s": abs(float(out[3])), "sxN": float(out[3]), "syN": 0.0}
        if abs(abs(holding) - TBmax) < 1e-3 * TBmax:
            continue
        if kink_distance(tire, slip, tire.FzN, car.r * state[2]) < 1e-3:
            continue
        x = np.concatenate([state, [TD, TBmax, alpha], p_tire, p_car])
        steps = 1e-4 * np.maximum(np.abs(x), 1e-3)
        n_t = p_tire.size
        slices = {
            "state": slice(0, 4),
            "TD": slice(4, 5),
            "TBmax": slice(5, 6),
            "alpha": slice(6, 7),
            "p_tire": slice(7, 7 + n_t),
            "p_car": slice(7 + n_t, None),
        }
        point = {
            "state": state,
            "TD": TD,
            "TBmax": TBmax,
            "alpha": alpha,
            "p_tire": p_tire,
            "p_car": p_car,
        }
        check_jacobian(J, point, slices, x, steps, rtol=1e-6)
        checked += 1
    assert checked >= 40


SINGULAR_POINTS = {
    "v = 0": dict(vx=0.0, vy=0.0, Omega=20.0),
    "Omega = 0": dict(vx=10.0, vy=0.5, Omega=0.0),
    "both zero": dict(vx=0.0, vy=0.0, Omega=0.0),
    "locked at speed": dict(vx=30.0, vy=0.0, Omega=0.0),
    "reverse rolling": dict(vx=-5.0, vy=0.0, Omega=-16.0),
    "s at sM": dict(vx=10.0, vy=0.0, Omega=None, target="sM"),
    "s at sS": dict(vx=10.0, vy=0.0, Omega=None, target="sS"),
    "large slip": dict(vx=0.5, vy=40.0, Omega=300.0),
    "eps_v joint": dict(vx=0.0, vy=0.0, Omega=None, target="eps_v"),
}


@pytest.mark.parametrize("which", ["paper", "hmmwv"])
@pytest.mark.parametrize("case", list(SINGULAR_POINTS))
@pytest.mark.parametrize("Fz_factor", [1.0, 0.0])
def test_no_nan_or_inf_at_singular_points(which, case, Fz_factor, tire, hmmwv):
    tire = tire if which == "paper" else hmmwv
    rD, point = 0.3, dict(SINGULAR_POINTS[case])
    target = point.pop("target", None)
    if target in ("sM", "sS"):
        # longitudinal slip exactly at sM (sS) of the pure characteristic (hx = 1 here)
        tire = replace(
            tire,
            dFy0=None,
            FyM=None,
            syM=None,
            FyS=None,
            syS=None,
            dFy0_2=None,
            FyM_2=None,
            syM_2=None,
            FyS_2=None,
            syS_2=None,
        )
        s_target = getattr(tire, "sx" + target[1])
        # sxN = (rD*Omega - vx)/(rD*Omega + vN) = s  =>  Omega = (vx + s*vN)/(rD*(1 - s))
        point["Omega"] = (point["vx"] + s_target * tire.vN) / (rD * (1 - s_target))
    if target == "eps_v":
        point["Omega"] = tire.eps_v / rD
    F = tire_function(tire)
    J = jacobian_function(F, TIRE_ARGS, TIRE_ARGS)
    out = J(**point, Fz=Fz_factor * tire.FzN, xe=0.004, ye=-0.002, rD=rD, p=tire_vector(tire))
    values, jac = np.array(out["y"]), np.array(out["J"])
    assert np.all(np.isfinite(values)), values
    assert np.all(np.isfinite(jac))
    if target in ("sM", "sS"):
        assert float(F(**point, Fz=tire.FzN, xe=0, ye=0, rD=rD, p=tire_vector(tire))["s"]) == (
            pytest.approx(s_target, rel=1e-12)
        )


def test_quarter_car_finite_at_rest_and_locked(tire, car):
    F = quarter_car_function(tire)
    names = ["state", "TD", "TBmax", "alpha", "p_tire", "p_car"]
    J = jacobian_function(F, names, names)
    for state, TD, TBmax in [
        ([0, 0, 0, 0], 0.0, 0.0),
        ([0, 0, 0, 0.005], 0.0, 2000.0),
        ([5, 20, 0, -0.01], 0.0, 2000.0),
        ([5, -3, -10, 0.0], 300.0, 0.0),
    ]:
        y, jac = J(state, TD, TBmax, 0.26, tire_vector(tire), car_vector(car))
        assert np.all(np.isfinite(np.array(y)))
        assert np.all(np.isfinite(np.array(jac)))

"""The tire moments (docs/model/moments.md): trail, aligning torque, rolling resistance,
overturning moment, camber force, load cap and radius weight.

Expected values are computed here from the formulas of Rill's book and
Chrono 8's ``ChTMeasyTire`` as written in the docs, independently of the
package's code.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from tests.conftest import jacobian_function
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.functions import MOMENT_INPUTS, tire_function, tire_moment_function
from tmeasy_sym.model.functions import tire_vector as vector
from tmeasy_sym.model.moments import EPS_ROLL, normalized_trail, radius_weight
from tmeasy_sym.params.layout import TireValues
from tmeasy_sym.params.sets import paper_tire
from tmeasy_sym.params.tires import load_tire

ARGS = list(MOMENT_INPUTS[:-1])


def rill_trail(sy: float, nL0: float, sy0: float, syE: float) -> float:
    """Rill's normalized trail n/L, written out from the book (docs/model/moments.md)."""
    a, w = abs(sy), sy0 / syE
    if a <= sy0:
        s = a / sy0
        return nL0 * ((1 - w) * (1 - s) + w * (1 - (3 - 2 * s) * s * s))
    if a <= syE:
        return -nL0 * (1 - w) * (a - sy0) / sy0 * ((syE - a) / (syE - sy0)) ** 2
    return 0.0


def deflection(tire, Fz: float) -> float:
    """Root dz > 0 of a2*dz^2 + a1*dz = Fz with Rill's a1, a2 (numpy.roots)."""
    c1, c2 = tire.cz1, tire.cz2
    a1, a2 = math.sqrt(2 * c1**2 - c2**2), (c2**2 - c1**2) / (4 * tire.FzN)
    if a2 == 0:
        return Fz / a1
    return float(max(r.real for r in np.roots([a2, a1, -Fz]) if r.real >= 0))


def hy_of(tire, Fz: float) -> float:
    x, y = tire.characteristic_at("x", Fz), tire.characteristic_at("y", Fz)
    rx, ry = x[1] / x[0], y[1] / y[0]
    return y[2] / (x[2] + y[2]) + ry / (rx + ry)


def rolling_point(tire, sy: float, Fz: float, Omega: float = 40.0, rD: float = 0.45) -> dict:
    """Free rolling (sx = 0) at the physical lateral slip sy = hy*syN."""
    vy = -sy * (rD * abs(Omega) + tire.vN / hy_of(tire, Fz))
    return dict(vx=rD * Omega, vy=vy, Omega=Omega, Fz=Fz, xe=0.0, ye=0.004, gamma=0.0, rD=rD)


@pytest.fixture(scope="module")
def hmmwv_set():
    return load_tire("hmmwv")


# -- the trail ---------------------------------------------------------------


@pytest.mark.parametrize("sy", [0.0, 0.05, -0.1, 0.2, 0.40726, 0.5, -0.7, 0.82534, 0.9, 2.0])
def test_normalized_trail_against_hand_formula(sy: float) -> None:
    nL0, sy0, syE = 0.178, 0.40726, 0.82534  # HMMWV at FzN
    assert float(normalized_trail(sy, nL0, sy0, syE)) == pytest.approx(
        rill_trail(sy, nL0, sy0, syE), rel=1e-13, abs=1e-16
    )


@pytest.mark.parametrize("sy", [0.03, -0.2, 0.45, 0.7, -0.87])
def test_trail_of_the_function_against_hand_computation(sy: float, hmmwv_set) -> None:
    tire = hmmwv_set
    Fz = 1.5 * tire.FzN
    # linear in the load: the mean of the values at FzN and 2*FzN at 1.5*FzN
    names = ("nL0", "sy0", "syE")
    nL0, sy0, syE = (0.5 * (getattr(tire, n) + getattr(tire, n + "_2")) for n in names)
    L = 2 * math.sqrt(tire.r0 * deflection(tire, Fz))
    out = tire_moment_function(tire)(**rolling_point(tire, sy, Fz), p=vector(tire))
    assert float(out["L"]) == pytest.approx(L, rel=1e-12)
    assert float(out["n"]) == pytest.approx(rill_trail(sy, nL0, sy0, syE) * L, rel=1e-9)
    assert float(out["Mz"]) == pytest.approx(-float(out["n"]) * float(out["Fy"]), rel=1e-12)


def one_sided_slopes(f, x: float, h: float = 1e-7) -> tuple[float, float]:
    return (f(x) - f(x - h)) / h, (f(x + h) - f(x)) / h


@pytest.mark.parametrize("joint", ["sy0", "syE", "zero"])
def test_trail_is_c1_at_its_joints(joint: str) -> None:
    nL0, sy0, syE, eps = 0.178, 0.40726, 0.82534, 1e-4

    def f(s):
        return float(normalized_trail(s, nL0, sy0, syE, eps))

    x = {"sy0": sy0, "syE": syE, "zero": 0.0}[joint]
    # step small against the curvature scale eps of the smoothed |sy| at 0
    left, right = one_sided_slopes(f, x, 1e-10 if joint == "zero" else 1e-7)
    assert f(x - 1e-12) == pytest.approx(f(x + 1e-12), abs=1e-10)
    assert left == pytest.approx(right, abs=2e-5 * nL0 / sy0)
    if joint == "sy0":  # the slope -nL0*(1 - w)/sy0 of both pieces
        assert right == pytest.approx(-nL0 * (1 - sy0 / syE) / sy0, rel=1e-5)
    if joint != "sy0":
        assert abs(right) < 1e-4


# -- finite values and Jacobians ---------------------------------------------


def moment_jacobian(tire):
    F = tire_moment_function(tire)
    return F, jacobian_function(F, [*ARGS, "p"], [*ARGS, "p"])


def singular_points(tire) -> dict:
    Fz = tire.FzN
    return {
        "Omega = 0": dict(vx=5.0, vy=0.3, Omega=0.0, Fz=Fz),
        "v = 0": dict(vx=0.0, vy=0.0, Omega=20.0, Fz=Fz),
        "at rest": dict(vx=0.0, vy=0.0, Omega=0.0, Fz=Fz),
        "Fz = 0": dict(vx=5.0, vy=0.3, Omega=11.0, Fz=0.0),
        "Fz = 0 at rest": dict(vx=0.0, vy=0.0, Omega=0.0, Fz=0.0),
        "sy = sy0": {**rolling_point(tire, tire.sy0, Fz), "xe": 0.0},
        "sy = syE": {**rolling_point(tire, tire.syE, Fz), "xe": 0.0},
        "rD*Omega at eps_roll": dict(vx=0.1, vy=0.0, Omega=EPS_ROLL / 0.45, Fz=Fz),
    }


@pytest.mark.parametrize("gamma", [0.0, 0.05])
def test_no_nan_or_inf_at_singular_points(gamma: float, hmmwv_set) -> None:
    tire = hmmwv_set
    _, J = moment_jacobian(tire)
    for case, point in singular_points(tire).items():
        args = {"xe": 0.003, "ye": -0.002, "rD": 0.45, **point, "gamma": gamma}
        out = J(**args, p=vector(tire))
        assert np.all(np.isfinite(np.array(out["y"]))), case
        assert np.all(np.isfinite(np.array(out["J"]))), case


def test_moments_vanish_at_zero_load_and_my_at_standstill(hmmwv_set) -> None:
    F = tire_moment_function(hmmwv_set)
    p = vector(hmmwv_set)
    at_zero = F(vx=5, vy=0.3, Omega=11, Fz=0, xe=0, ye=0, gamma=0.05, rD=0.45, p=p)
    assert (float(at_zero["Mz"]), float(at_zero["Mx"]), float(at_zero["My"])) == (0, 0, 0)
    standing = F(vx=0.01, vy=0, Omega=0, Fz=9000, xe=0, ye=0, gamma=0, rD=0.45, p=p)
    assert float(standing["My"]) == 0.0


def trail_kink_distance(tire, out, Fz) -> float:
    """Relative distance of |sy| to sy0, syE (C1 joints) and of sy to the eps_s band."""
    q = Fz / tire.FzN
    sy0 = tire.sy0 + (tire.sy0_2 - tire.sy0) * (q - 1)
    syE = tire.syE + (tire.syE_2 - tire.syE) * (q - 1)
    sy = abs(float(out["syN"])) * hy_of(tire, Fz)
    return min(abs(sy - sy0) / sy0, abs(sy - syE) / syE, abs(sy - tire.eps_s) / tire.eps_s)


@pytest.mark.parametrize("near_standstill", [False, True])
def test_moment_jacobians_match_finite_differences(near_standstill: bool, hmmwv_set) -> None:
    from tests.unit.test_derivatives import check_jacobian, kink_distance

    tire = hmmwv_set
    F, J = moment_jacobian(tire)
    p = vector(tire)
    rng = np.random.default_rng(21 if near_standstill else 4)
    scale = 0.01 if near_standstill else 1.0
    checked, worst = 0, 0.0
    for _ in range(50):
        point = {
            "vx": rng.uniform(-30, 30) * scale,
            "vy": rng.uniform(-3, 3) * scale,
            "Omega": rng.uniform(-90, 90) * scale,
            "Fz": rng.uniform(0.4, 1.9) * tire.FzN,
            "xe": rng.uniform(-0.02, 0.02),
            "ye": rng.uniform(-0.02, 0.02),
            "gamma": rng.uniform(-0.08, 0.08),
            "rD": rng.uniform(0.42, 0.47),
        }
        out = F(**point, p=p)
        rD_Omega = point["rD"] * point["Omega"]
        if kink_distance(tire, out, point["Fz"], rD_Omega) < 1e-3:
            continue
        if trail_kink_distance(tire, out, point["Fz"]) < 1e-3:
            continue
        if abs(abs(rD_Omega) - EPS_ROLL) < 1e-3 * EPS_ROLL:
            continue
        x = np.array([point[k] for k in ARGS] + list(p))
        steps = 1e-4 * np.maximum(np.abs(x), 1e-3)
        slices = {k: slice(i, i + 1) for i, k in enumerate(ARGS)}
        slices["p"] = slice(len(ARGS), None)
        check_jacobian(J, {**point, "p": p}, slices, x, steps, rtol=1e-6)
        checked += 1
    assert checked >= 30, worst


# -- consistency with the forces, the cap, the radius weight -------------------


@pytest.mark.parametrize("name", ["paper", "hmmwv"])
def test_forces_of_the_moment_function_equal_tire_function(name: str) -> None:
    tire = paper_tire() if name == "paper" else load_tire(name)
    point = dict(vx=9.0, vy=0.4, Omega=31.0, Fz=1.2 * tire.FzN, xe=0.002, ye=-0.001, rD=0.3)
    a = tire_function(tire)(**point, p=vector(tire))
    b = tire_moment_function(tire)(**point, gamma=0.0, p=vector(tire))
    for key in ("Fx", "Fy", "dxe", "dye", "sxN", "syN", "s"):
        assert float(b[key]) == float(a[key]), key
    if name == "paper":  # no moment data: every moment is 0
        assert (float(b["Mz"]), float(b["Mx"]), float(b["My"]), float(b["L"])) == (0, 0, 0, 0)


def test_load_cap_holds_the_forces_above_it(hmmwv_set) -> None:
    tire = replace(hmmwv_set, Fz_cap=1.5 * hmmwv_set.FzN)
    F, p = tire_function(tire), vector(tire)
    point = dict(vx=9.0, vy=0.4, Omega=31.0, xe=0.002, ye=-0.001, rD=0.45)
    at_cap = F(**point, Fz=1.5 * tire.FzN, p=p)
    above = F(**point, Fz=2.5 * tire.FzN, p=p)
    assert float(above["Fx"]) == float(at_cap["Fx"]) and float(above["Fy"]) == float(at_cap["Fy"])
    uncapped = replace(tire, Fz_cap=None)
    free = tire_function(uncapped)(**point, Fz=1.2 * tire.FzN, p=vector(uncapped))
    below = F(**point, Fz=1.2 * tire.FzN, p=p)
    assert float(below["Fx"]) == float(free["Fx"])  # below the cap: unchanged


def test_radius_weight_by_hand(hmmwv_set) -> None:
    tire = hmmwv_set  # rD_weight 0.375 at FzN, 0.75 at 2*FzN
    tv = TireValues.numeric(tire)
    w1, w2 = 0.375, 0.75
    q_star = (1 + w2 - 2 * w1) / (2 * (w2 - w1))  # 4/3: d/dq[(1 - w(q))*q] = 0
    for q, expected in [(0.5, 0.1875), (1.0, w1), (1.2, 0.45), (q_star, 0.5), (2.0, 0.5)]:
        assert float(radius_weight(tv, q * tire.FzN)) == pytest.approx(expected, rel=1e-12)
    constant = TireValues.numeric(replace(tire, rD_weight_2=None))
    assert float(radius_weight(constant, 2 * tire.FzN)) == w1


def test_overturning_moment_is_chronos_for_a_linear_spring(hmmwv_set) -> None:
    tire = hmmwv_set  # cz1 = cz2: a linear spring, both edges on the road at FzN
    F, p = tire_moment_function(tire), vector(tire)
    for gamma in (0.01, -0.03):
        out = F(vx=10, vy=0, Omega=22, Fz=tire.FzN, xe=0, ye=0, gamma=gamma, rD=0.45, p=p)
        # Chrono 8: Mx = -cz*b^2/12*gamma; ours has sin(gamma)*cos(gamma) for gamma
        chrono = -tire.cz1 * tire.width**2 / 12 * math.sin(gamma) * math.cos(gamma)
        assert float(out["Mx"]) == pytest.approx(chrono, rel=1e-12)


def test_overturning_moment_is_continuous_where_an_edge_lifts(hmmwv_set) -> None:
    tire = hmmwv_set
    F, p = tire_moment_function(tire), vector(tire)
    gamma = 0.05
    h = 0.5 * tire.width * math.sin(gamma)
    Fz_edge = tire.cz1 * h  # linear spring: dz = |h| where the edge lifts
    # triangle: t = -(1 - 2/3*sqrt(dz/|h|)) -> -1/3 at dz = |h|, the trapezoid's -h/(3*dz)
    point = dict(vx=1, vy=0, Omega=2, xe=0, ye=0, gamma=gamma, rD=0.45, p=p)
    values = [float(F(**point, Fz=Fz_edge * (1 + d))["Mx"]) for d in (-1e-9, 1e-9)]
    assert values[0] == pytest.approx(values[1], rel=1e-8)
    expected = -Fz_edge * 0.5 * tire.width / 3 * math.cos(gamma)
    assert values[1] == pytest.approx(expected, rel=1e-7)


def test_rolling_resistance_by_hand(hmmwv_set) -> None:
    tire = hmmwv_set
    F, p = tire_moment_function(tire), vector(tire)
    Fz = 1.3 * tire.FzN
    rS = tire.r0 - deflection(tire, Fz)
    for Omega, sign in ((30.0, 1.0), (-30.0, -1.0)):
        out = F(vx=0.45 * Omega, vy=0, Omega=Omega, Fz=Fz, xe=0, ye=0, gamma=0, rD=0.45, p=p)
        assert float(out["My"]) == pytest.approx(-0.015 * Fz * rS * sign, rel=1e-12)


# -- parameters ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("changes", "field", "rule"),
    [
        ({"syE": None}, "syE", "all or none"),
        ({"sy0": 0.9}, "sy0", "must lie in"),
        ({"cz1": None, "cz2": None}, "nL0", "vertical stiffness"),
        ({"Fz_cap": 100.0}, "Fz_cap", "must be > FzN"),
        ({"rD_weight_2": 0.9}, "rD_weight_2", "at Fz = 0"),
        ({"fR": None}, "fR_2", "needs fR"),
        ({"nL0": -0.1}, "nL0", "must be > 0"),
    ],
)
def test_bad_moment_data_is_refused(changes, field, rule, hmmwv_set) -> None:
    with pytest.raises(ParameterError, match=rule) as err:
        replace(hmmwv_set, **changes)
    assert err.value.field == field


NEW_FIELDS = (
    "rD_weight_2",
    "Fz_cap",
    "nL0",
    "sy0",
    "syE",
    "nL0_2",
    "sy0_2",
    "syE_2",
    "fR",
    "fR_2",
)


def test_new_fields_are_symbolic_inputs_only_where_given(hmmwv_set) -> None:
    from tmeasy_sym.params.layout import tire_layout

    assert not set(NEW_FIELDS) & set(tire_layout(paper_tire()).names)  # the paper's p unchanged
    layout = tire_layout(hmmwv_set)
    p = vector(hmmwv_set)
    # values of HMMWV_TMeasyTire.json, as typed there
    typed = dict(rD_weight_2=0.75, Fz_cap=29969.893, nL0=0.178, nL0_2=0.19, fR=0.015)
    for name, value in typed.items():
        assert p[layout.index(name)] == value


def test_smooth_sign_is_exact_outside_monotonic_and_odd() -> None:
    from tmeasy_sym.model.smooth import smooth_sign

    eps = 0.1

    def f(x):
        return float(smooth_sign(x, eps))

    assert (f(0.0), f(eps), f(-eps), f(3.0), f(-3.0)) == (0.0, 1.0, -1.0, 1.0, -1.0)
    u = 0.4  # the quintic (15u - 10u^3 + 3u^5)/8
    assert f(u * eps) == pytest.approx((15 * u - 10 * u**3 + 3 * u**5) / 8, rel=1e-14)
    assert f(-u * eps) == -f(u * eps)
    left, right = one_sided_slopes(f, eps, 1e-9)
    assert abs(left) < 1e-6 and right == 0.0  # slope 0 on both sides of the joint
    xs = np.linspace(-2 * eps, 2 * eps, 401)
    values = [f(x) for x in xs]
    assert np.all(np.diff(values) >= 0) and max(map(abs, values)) <= 1.0

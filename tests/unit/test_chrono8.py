"""convention="chrono8" against an independent transcription of Chrono 8.

The transcription is tests/chrono8_reference.py.

Agreement target 1e-9 relative, with an absolute floor of ATOL_N near zero
force.  The tires are taken with eps_s = eps_v = 0 (the exact norm and |x|) so
that the model and the float transcription compute the same function at every
slip, the origin and the tiny slips included.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from tests import chrono8_reference as ref
from tmeasy_sym.cli.main import main
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.functions import (
    car_vector,
    quarter_car_torque_function,
    steady_force_function,
    tire_function,
    tire_vector,
)
from tmeasy_sym.params.layout import TireStructure
from tmeasy_sym.params.parameters import QuarterCarParameters
from tmeasy_sym.params.tires import load_tire

SETS = ("paper", "hmmwv", "hmmwv-converted", "suv-converted")
RTOL = 1e-9
ATOL_N = 1e-9  # [N] absolute floor, for forces that are (nearly) zero
LOADS = (0.25, 0.5, 1.0, 1.5, 2.0)  # [FzN]


def chrono_tire(name: str, **changes):
    return dataclasses.replace(
        load_tire(name), convention="chrono8", eps_s=0.0, eps_v=0.0, **changes
    )


def slip_grid(tire, axis: str) -> list[float]:
    """0, tiny, small, sM, between sM and sS, sS, beyond sS; both signs."""
    sM = getattr(tire, f"s{axis}M") or tire.sxM
    sS = getattr(tire, f"s{axis}S") or tire.sxS
    pos = [1e-7, 1e-3, 0.5 * sM, sM, 0.5 * (sM + sS), sS, 1.5 * sS, 3.0]
    return [0.0, *pos, *(-s for s in pos)]


def relative_error(model: float, expected: float) -> float:
    return abs(model - expected) / max(abs(expected), ATOL_N / RTOL)


def steady_errors(tire) -> float:
    F, p = steady_force_function(tire), tire_vector(tire)
    worst = 0.0
    for q in LOADS:
        Fz = q * tire.FzN
        hx, hy = ref.normalizing_factors(tire, Fz)
        for sx in slip_grid(tire, "x"):
            for sy in slip_grid(tire, "y"):
                # the model takes the normalized slips, Chrono the physical ones
                Fx, Fy = (float(v) for v in F(sx / hx, sy / hy, Fz, p))
                rx, ry = ref.steady_forces(tire, sx, sy, Fz)
                worst = max(worst, relative_error(Fx, rx), relative_error(Fy, ry))
    return worst


@pytest.mark.parametrize("name", SETS)
def test_steady_forces_agree_with_chrono8(name):
    assert steady_errors(chrono_tire(name)) <= RTOL


def test_steady_forces_with_road_friction_and_repair():
    # mu/mu0 scales FM, sM, FS, sS (not dF0); a dFx0 below 2*FxM/sxM makes Chrono's repair act
    low_mu = chrono_tire("hmmwv", mu=0.55)
    assert steady_errors(low_mu) <= RTOL
    base = load_tire("hmmwv")
    weak = chrono_tire("hmmwv", repair="chrono", dFx0=1.2 * base.FxM / base.sxM)
    assert steady_errors(weak) <= RTOL
    # the repair really acts there: Chrono's combined dF0 is raised in the pure x direction
    dF0, FM, sM, _, _ = ref.axis_values(weak, "x", weak.FzN)
    assert dF0 < 2.0 * FM / sM


def test_paper_and_chrono8_differ_where_the_repair_acts():
    base = load_tire("hmmwv")
    weak = dict(repair="chrono", dFx0=1.2 * base.FxM / base.sxM, eps_s=0.0)
    paper = dataclasses.replace(base, **weak)
    chrono = dataclasses.replace(paper, convention="chrono8")
    sxN = 0.3 * base.sxM
    values = [
        float(steady_force_function(t)(sxN, 0.4 * sxN, base.FzN, tire_vector(t))[0])
        for t in (paper, chrono)
    ]
    # paper: per axis before hx; Chrono: after hx, per direction -> different forces
    assert abs(values[0] - values[1]) > 1e-3 * abs(values[1])


def rates_errors(tire, rng, n: int = 400) -> float:
    F, p = tire_function(tire), tire_vector(tire)
    worst = 0.0
    for _ in range(n):
        Fz = tire.FzN * rng.uniform(0.25, 2.0)
        rD = 0.3 + 0.2 * rng.uniform()
        Omega = rng.choice([0.0, rng.uniform(-60, 60), 1e-4])
        vx = rD * Omega * (1 + rng.uniform(-0.5, 0.5)) + rng.choice([0.0, rng.uniform(-2, 2)])
        vy = rng.choice([0.0, rng.uniform(-3, 3)])
        xe, ye = rng.uniform(-0.03, 0.03, size=2)
        out = F(vx, vy, Omega, Fz, xe, ye, rD, p)
        r = ref.tire_rates(tire, vx, vy, Omega, Fz, xe, ye, rD)
        for model, expected in zip(out[:4], (r.Fx, r.Fy, r.dxe, r.dye), strict=True):
            worst = max(worst, relative_error(float(model), expected))
    return worst


@pytest.mark.parametrize("name", SETS)
def test_deflection_rates_agree_with_chrono8(name):
    assert rates_errors(chrono_tire(name), np.random.default_rng(11)) <= RTOL


def test_standstill_rate_uses_vN_times_hx():
    """At rest (s = 0, f = dF0): dxe/dt = -vTx*cx*xe/(vTx*dx + dF0).

    vTx = vN under the paper's convention, vN*hx under Chrono's (eq. 20 at s = 0).
    """
    paper = dataclasses.replace(load_tire("hmmwv"), eps_s=0.0)
    chrono = dataclasses.replace(paper, convention="chrono8")
    xe, Fz = 1e-3, paper.FzN
    hx, hy = ref.normalizing_factors(paper, Fz)
    dF0 = math.sqrt(0.5 * (paper.dFx0 * hx) ** 2 + 0.5 * (paper.dFy0 * hy) ** 2)  # phi = 45 deg
    for tire, vT in ((paper, paper.vN), (chrono, paper.vN * hx)):
        dxe = float(tire_function(tire)(0, 0, 0, Fz, xe, 0, 0.4, tire_vector(tire))[2])
        assert dxe == pytest.approx(-vT * paper.cx * xe / (vT * paper.dx + dF0), rel=1e-12)


def test_convention_is_validated():
    with pytest.raises(ParameterError, match="convention"):
        dataclasses.replace(load_tire("paper"), convention="chrono9")
    structure = TireStructure.of(load_tire("paper"))
    with pytest.raises(ParameterError, match="convention"):
        dataclasses.replace(structure, convention="Chrono")
    assert structure.convention == "paper" and load_tire("paper").convention == "paper"


def rk4(rhs, x0, h: float, n: int) -> np.ndarray:
    """The classical fixed-step Runge-Kutta scheme, the same for both right-hand sides."""
    out = np.empty((n + 1, len(x0)))
    out[0] = x = np.asarray(x0, dtype=float)
    for k in range(n):
        t = k * h
        k1 = rhs(t, x)
        k2 = rhs(t + h / 2, x + h / 2 * k1)
        k3 = rhs(t + h / 2, x + h / 2 * k2)
        k4 = rhs(t + h, x + h * k3)
        out[k + 1] = x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return out


def brake(t: float, Omega: float) -> float:
    """A braking-like torque: ramps to 3500 N m in 0.1 s, opposing the spin smoothly [N m]."""
    return -3500.0 * min(t / 0.1, 1.0) * math.tanh(Omega / 0.5)


def test_quarter_car_braking_trajectory_agrees_with_chrono8():
    """The quarter car braking from 15 m/s on the flat, 1.2 s of RK4 at h = 0.5 ms."""
    tire = chrono_tire("hmmwv")
    car = QuarterCarParameters(m=900.0, Theta=1.8, r=0.45)  # Fz = 8829 N ~ 1.03 FzN
    F = quarter_car_torque_function(tire)
    p_tire, p_car = tire_vector(tire), car_vector(car)

    def model(t, x):
        return np.array(F(x, 0.0, brake(t, x[2]), 0.0, p_tire, p_car)[0]).ravel()

    def chrono(t, x):
        return np.array(ref.quarter_car_ode(tire, car, x, 0.0, brake(t, x[2]), 0.0))

    x0 = [0.0, 15.0, 15.0 / car.r, 0.0]
    a, b = rk4(model, x0, 5e-4, 2400), rk4(chrono, x0, 5e-4, 2400)
    # the run brakes hard: the wheel nearly locks (|Fx| near FxM) and the car slows
    assert b[-1, 1] < 11.0 and np.max(np.abs(b[:, 2] * car.r - b[:, 1])) > 1.0
    scale = np.max(np.abs(b), axis=0)  # per state, the trajectory's own size
    assert np.max(np.abs(a - b) / scale) <= RTOL


def run_forces(capsys, *argv) -> dict:
    assert main(["forces", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_cli_forces_convention(capsys):
    tire = load_tire("hmmwv")
    out = run_forces(
        capsys, "--tire", "hmmwv", "--sx", "0.3", "--sy", "-0.2", "--convention", "chrono8"
    )
    expected = ref.steady_forces(
        dataclasses.replace(tire, convention="chrono8"), 0.3, -0.2, tire.FzN
    )
    assert (out["convention"], out["shape"]) == ("chrono8", "parabolic")
    assert out["Fx_N"] == pytest.approx(expected[0], rel=RTOL)
    assert out["Fy_N"] == pytest.approx(expected[1], rel=RTOL)
    paper = run_forces(capsys, "--tire", "hmmwv", "--sx", "0.3", "--sy", "-0.2")
    assert (paper["convention"], paper["shape"]) == ("paper", "cubic")
    assert abs(paper["Fx_N"] - out["Fx_N"]) > 10.0  # cubic against Chrono's parabolas


@pytest.mark.parametrize(
    "argv",
    [
        ("--convention", "chrono8", "--set", "convention=paper"),
        ("--convention", "chrono8", "--shape", "cubic"),
        ("--set", "convention=chrono7"),
        ("--convention", "chrono7"),
    ],
)
def test_cli_convention_errors(capsys, argv):
    try:
        code = main(["forces", "--sx", "0.1", *argv])
    except SystemExit as exit_info:  # argparse's own errors
        code = exit_info.code
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "convention" in err


@pytest.mark.parametrize("near_standstill", [False, True])
def test_chrono8_tire_jacobian_matches_finite_differences(near_standstill):
    from tests.conftest import jacobian_function
    from tests.unit.test_derivatives import (
        TIRE_ARGS,
        check_jacobian,
        kink_distance,
        random_tire_points,
    )

    tire = dataclasses.replace(load_tire("hmmwv"), convention="chrono8")
    F = tire_function(tire)
    J = jacobian_function(F, TIRE_ARGS, TIRE_ARGS)
    p = tire_vector(tire)
    checked = 0
    for point in random_tire_points(tire, np.random.default_rng(7), 60, near_standstill):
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


def test_convention_round_trips_through_toml(tmp_path):
    from tmeasy_sym.params.io_toml import read_toml, write_toml

    tire = dataclasses.replace(load_tire("hmmwv"), convention="chrono8")
    path = tmp_path / "tire.toml"
    write_toml(tire, path)
    assert read_toml(path) == tire
    assert 'convention = "chrono8"' in path.read_text()

"""Road friction: mu/mu0 scaling of the characteristic, mu as a symbolic value,
the FrictionProfile along x, and a hill simulation on a wet road."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from tests.conftest import central_difference_jacobian, hmmwv_like_tire
from tmeasy_sym.cli.main import main
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.combined import model_parameter_names
from tmeasy_sym.model.functions import (
    car_vector,
    quarter_car_function,
    quarter_car_torque_function,
    steady_force_function,
    tire_vector,
)
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.road.friction import FrictionProfile, smooth_step
from tmeasy_sym.sim.hill import hill_scenario, stop_time
from tmeasy_sym.sim.simulation import simulate


def _Fx(tire, sxN, syN=0.0, Fz=None):
    F = steady_force_function(tire)
    return float(F(sxN, syN, tire.FzN if Fz is None else Fz, tire_vector(tire))[0])


def _hx(tire):
    """hx of section 4 at FzN: sxM/(sxM+syM) + (FxM/dFx0)/(FxM/dFx0 + FyM/dFy0)."""
    rx, ry = tire.FxM / tire.dFx0, tire.FyM / tire.dFy0
    return tire.sxM / (tire.sxM + tire.syM) + rx / (rx + ry)


def test_defaults_and_rules():
    tire = paper_tire()
    assert (tire.mu0, tire.mu) == (1.0, 1.0)  # the paper set: mu0 = 1, the road = mu0
    assert replace(tire, mu0=0.8).mu == 1.0  # mu is fixed when the tire is made
    assert hmmwv_like_tire(mu0=0.8).mu == 0.8
    assert {"mu0", "mu"} <= set(model_parameter_names(tire))  # both are model values
    for name in ("mu", "mu0"):
        for bad in (0.0, -0.3):
            with pytest.raises(ParameterError, match=f"{name} = {bad}: must be > 0"):
                replace(tire, **{name: bad})
        with pytest.raises(ParameterError, match="must be finite"):
            replace(tire, **{name: math.nan})


def test_paper_tire_peak_at_mu_0_3():
    # hand numbers: FxM = 3200 N at sxM = 0.1, mu0 = 1 and hx = 1 (isotropic):
    # at mu = 0.3 the peak is 0.3*3200 = 960 N at sxN = 0.3*0.1 = 0.03,
    # and the sliding force 0.3*FxS = 0.3*3100 = 930 N beyond 0.3*sxS = 0.12.
    wet = replace(paper_tire(), mu=0.3)
    assert _Fx(wet, 0.03) == pytest.approx(960.0, rel=1e-12)
    assert _Fx(wet, 0.03 * 0.99) < 960.0 and _Fx(wet, 0.03 * 1.01) < 960.0
    assert _Fx(wet, 0.5) == pytest.approx(930.0, rel=1e-12)
    # dF0 is kept: the initial slope is 1e5 N whatever mu
    assert _Fx(wet, 1e-7) / 1e-7 == pytest.approx(100_000.0, rel=1e-5)


def test_lateral_load_dependent_tire_peak_with_mu0():
    tire = hmmwv_like_tire(mu0=0.8)
    wet = replace(tire, mu=0.3)
    k = 0.3 / 0.8
    # pure longitudinal direction: combined sM = sxM/hx, FM = FxM (section 4), times mu/mu0
    peak = k * tire.sxM / _hx(tire)
    assert _hx(wet) == _hx(tire)  # hx is a ratio of values scaled alike
    assert _Fx(wet, peak) == pytest.approx(k * tire.FxM, rel=1e-10)
    assert _Fx(wet, 0.98 * peak) < k * tire.FxM > _Fx(wet, 1.02 * peak)


def test_scaling_equals_a_tire_with_the_scaled_characteristic():
    """mu = 0.3 behaves as the set with FM, sM, FS, sS (and twins) times 0.3 and mu = mu0,
    and that set passes every rule of the characteristic (they are scale-invariant)."""
    tire = hmmwv_like_tire()
    k = 0.3
    scaled = {
        n: k * getattr(tire, n)
        for axis in "xy"
        for suffix in ("", "_2")
        for n in tire.characteristic_names(axis, suffix)[1:]
    }
    twin = replace(tire, **scaled)  # validated on construction
    wet = replace(tire, mu=k)
    for sx, sy, Fz in [(0.01, 0.0, 9000.0), (0.05, 0.03, 12000.0), (0.4, -0.2, 6000.0)]:
        F1 = steady_force_function(wet)(sx, sy, Fz, tire_vector(wet))
        F2 = steady_force_function(twin)(sx, sy, Fz, tire_vector(twin))
        np.testing.assert_allclose(
            np.array(ca.vertcat(*F1)), np.array(ca.vertcat(*F2)), rtol=1e-12
        )


def test_jacobian_wrt_mu_against_finite_differences():
    tire = hmmwv_like_tire(mu0=0.8, mu=0.6)
    i = model_parameter_names(tire).index("mu")
    F = steady_force_function(tire)
    p = ca.MX.sym("p", len(tire_vector(tire)))
    for sx, sy in [(0.02, 0.01), (0.2, 0.05), (0.9, 0.3)]:  # adhesion, transition, sliding
        out = ca.vertcat(*F(sx, sy, 9500.0, p))
        J = ca.Function("J", [p], [ca.jacobian(out, p)[:, i]])
        p0 = tire_vector(tire)

        def f(z, sx=sx, sy=sy, p0=p0):
            q = p0.copy()
            q[i] = z[0]
            return np.array(ca.vertcat(*F(sx, sy, 9500.0, q))).ravel()

        fd = central_difference_jacobian(f, np.array([tire.mu]), np.array([1e-4]))
        np.testing.assert_allclose(np.array(J(p0)), fd, rtol=1e-7, atol=1e-6)
        assert np.any(np.abs(fd) > 1.0)  # mu does change the force


def test_set_mu_through_the_forces_command(capsys):
    assert main(["forces", "--sx", "0.03", "--set", "mu=0.3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["Fx_N"] == pytest.approx(960.0, rel=1e-12)  # 0.3*FxM of the paper tire


# -- the profile along x -----------------------------------------------------


def test_profile_levels_and_validation():
    prof = FrictionProfile.steps(x=[20.0, 40.0], factors=[1.0, 0.3, 0.8], width=0.5)
    assert prof(19.75) == 1.0 and prof(20.25) == 0.3 and prof(39.0) == 0.3 and prof(50.0) == 0.8
    assert prof(20.0) == pytest.approx(0.65, rel=1e-15)  # S(1/2) = 1/2: the middle
    assert prof.levels() == (
        (-math.inf, 19.75, 1.0),
        (20.25, 39.75, 0.3),
        (40.25, math.inf, 0.8),
    )
    np.testing.assert_array_equal(prof(np.array([0.0, 100.0])), [1.0, 0.8])
    assert hash(prof) == hash(FrictionProfile.steps(x=[20, 40], factors=[1, 0.3, 0.8], width=0.5))
    with pytest.raises(ParameterError, match="needs len"):
        FrictionProfile.steps(x=[20.0], factors=[1.0], width=0.5)
    with pytest.raises(ParameterError, match="at least width"):
        FrictionProfile.steps(x=[20.0, 20.2], factors=[1.0, 0.5, 1.0], width=0.5)
    with pytest.raises(ParameterError, match="must all be > 0"):
        FrictionProfile.steps(x=[20.0], factors=[1.0, 0.0], width=0.5)
    with pytest.raises(ParameterError, match="width"):
        FrictionProfile.steps(x=[20.0], factors=[1.0, 0.5], width=0.0)


def test_profile_is_c2_and_monotone_in_a_step():
    prof = FrictionProfile.steps(x=[20.0], factors=[1.0, 0.3], width=0.5)
    s = ca.SX.sym("s")
    mu = prof(s)
    d1 = ca.gradient(mu, s)
    d2 = ca.gradient(d1, s)
    f = ca.Function("f", [s], [mu, d1, d2])
    for joint in (19.75, 20.25):  # value, slope and curvature are continuous: 0 on both sides
        for side in (-1e-9, 1e-9):
            _, a, b = (float(v) for v in f(joint + side))
            assert abs(a) < 1e-6 and abs(b) < 1e-2
    xs = np.linspace(19.75, 20.25, 201)
    values = np.array([float(f(x)[0]) for x in xs])
    assert np.all(np.diff(values) < 0)
    # S'(1/2) = 30/16: the steepest slope is (0.3 - 1)*1.875/width
    assert float(f(20.0)[1]) == pytest.approx(-0.7 * 1.875 / 0.5, rel=1e-12)
    assert smooth_step(0.5) == 0.5


def test_quarter_car_meets_mu_times_the_profile():
    tire, car = paper_tire(), paper_quarter_car()
    prof = FrictionProfile.steps(x=[20.0], factors=[1.0, 0.3], width=0.5)
    wet = replace(tire, mu=0.3)
    past, before = [30.0, 10.0, 0.0, 0.0], [0.0, 10.0, 0.0, 0.0]  # locked wheel, sliding
    pc = car_vector(car)
    for make in (quarter_car_function, quarter_car_torque_function):
        F, plain = make(tire, "SX", prof), make(tire, "SX")
        # 10 m past the step the tire meets mu*0.3; 20 m before it, mu itself
        Fx_past = float(F(past, 0.0, 0.0, 0.0, tire_vector(tire), pc)[1])
        assert Fx_past == float(plain(past, 0.0, 0.0, 0.0, tire_vector(wet), pc)[1])
        Fx_before = float(F(before, 0.0, 0.0, 0.0, tire_vector(tire), pc)[1])
        assert Fx_before == float(plain(before, 0.0, 0.0, 0.0, tire_vector(tire), pc)[1])
        # hand numbers: sliding at s = v/vN = 200, so f = 0.3*FxS/s = 930/200 = 4.65 N;
        # with xe = 0 eq. 20 gives Fx = dx*dxe = -f*v*dx/(vN*dx + f) = -69750/79.65 N
        assert Fx_past == pytest.approx(-4.65 * 10.0 * 1500.0 / (0.05 * 1500.0 + 4.65), rel=1e-12)


def test_hill_on_a_wet_road_against_the_closed_forms():
    """mu = 0.5 on the paper's hill: TD = 932.8 N m > r*0.5*FxM spins the wheel, and the
    brake locks it only after it has stopped the spin.  While it spins (sxN > sS*mu/mu0)
    m*dv/dt = mu/mu0*FxS - m*g*sin(alpha); in the locked slide uphill
    m*dv/dt = -(mu/mu0*FxS + m*g*sin(alpha))."""
    tire, car = replace(paper_tire(), mu=0.5), paper_quarter_car()
    result = simulate(hill_scenario(), tire=tire, car=car)
    FS, downhill = 0.5 * tire.FxS, car.m * car.g * math.sin(math.radians(15.0))
    t, v, Omega = result.t, result.outputs["v [m/s]"], result.outputs["Omega [rad/s]"]
    t_stop = stop_time(result)
    spin = (t > 2.0) & (t < 4.5)  # driven, wheel spinning
    locked = (t > 4.505) & (np.abs(Omega) < 1e-6) & (t < t_stop - 0.02)
    locked &= t > t[locked][0] + 0.1  # after the tire deflection's transient at the lock
    for mask, a in ((spin, (FS - downhill) / car.m), (locked, -(FS + downhill) / car.m)):
        assert mask.sum() > 20
        assert np.polyfit(t[mask], v[mask], 1)[0] == pytest.approx(a, rel=1e-4)
    np.testing.assert_allclose(result.outputs["Fx [N]"][locked], -FS, rtol=1e-4)


def test_simulate_takes_a_profile():
    """A profile at factor 0.5 over the whole manoeuvre (its step lies at 1 km) is mu = 0.5."""
    tire, car = paper_tire(), paper_quarter_car()
    scenario = hill_scenario(end=8.0, release=7.0)
    prof = FrictionProfile.steps(x=[1000.0], factors=[0.5, 1.0], width=1.0)
    a = simulate(scenario, tire=tire, car=car, friction=prof)
    b = simulate(scenario, tire=replace(tire, mu=0.5), car=car)
    # the same model up to the factor's arithmetic: equal to IDAS's tolerances
    for key, atol in (("x [m]", 1e-6), ("v [m/s]", 1e-6), ("Fx [N]", 1e-3)):
        np.testing.assert_allclose(a.outputs[key], b.outputs[key], rtol=1e-6, atol=atol)


def test_curves_show_the_road_characteristic(capsys):
    assert main(["curves", "--set", "mu=0.3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    (maxima,) = (v for k, v in out.items() if k.startswith("Fz_"))  # one load: no load law
    assert maxima["FxM_N"] == pytest.approx(0.3 * 3200.0, rel=1e-6)  # 0.3*FxM, paper tire

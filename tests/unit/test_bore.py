"""The bore torque (tmeasy_sym.model.bore, docs/model/bore.md) against hand computations."""

from __future__ import annotations

import math
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.bore import (
    BORE_INPUTS,
    BORE_OUTPUTS,
    bore_function,
    patch_length_at,
    torsion_estimate,
)
from tmeasy_sym.model.functions import tire_vector
from tmeasy_sym.params.sets import paper_tire
from tmeasy_sym.params.tires import load_tire


def cubic_reference(s, dF0, FM, sM, FS, sS):
    """F(s) of docs/model/characteristic.md#cubic, s >= 0, written out independently."""
    if s <= sM:
        sigma = s / sM
        return dF0 * s / (1 + sigma * (sigma + dF0 * sM / FM - 2))
    if s <= sS:
        tau = (s - sM) / (sS - sM)
        return FM - (FM - FS) * tau**2 * (3 - 2 * tau)
    return FS


def force_like(y1, y2, q):
    return q * (2 * y1 - y2 / 2 - (y1 - y2 / 2) * q)


def slip_like(x1, x2, q):
    return x1 + (x2 - x1) * (q - 1)


def hmmwv_bore_characteristic(Fz, cos2=0.5):
    """The hmmwv set's combined characteristic in the direction cos^2(phi) by hand
    (45 degrees, cos2 = 1/2, at pure bore slip).

    Values of tmeasy_sym/params/sets/hmmwv.toml (Chrono's HMMWV_TMeasyTire.json);
    docs/model/load.md for the load laws, docs/model/slip.md for hx, hy and the
    combination with cos^2 = sin^2 = 1/2.
    """
    q = Fz / 8562.8266
    x = (151447.29, 236412.79, 7575.3614, 12808.276, 0.12, 0.15, 4657.9208, 8625.3352, 0.9, 0.95)
    y = (50931.693, 94293.847, 6615.0404, 12509.947, 0.38786, 0.38786, 6091.5092, 11443.875)
    y = (*y, 0.82534, 0.91309)

    def char(v):
        return (
            force_like(v[0], v[1], q),
            force_like(v[2], v[3], q),
            slip_like(v[4], v[5], q),
            force_like(v[6], v[7], q),
            slip_like(v[8], v[9], q),
        )

    cx, cy = char(x), char(y)
    rx, ry = cx[1] / cx[0], cy[1] / cy[0]
    hx = cx[2] / (cx[2] + cy[2]) + rx / (rx + ry)
    hy = cy[2] / (cx[2] + cy[2]) + ry / (rx + ry)

    def comb(a, b):
        return math.sqrt(cos2 * a * a + (1 - cos2) * b * b)

    return (
        comb(cx[0] * hx, cy[0] * hy),
        comb(cx[1], cy[1]),
        comb(cx[2] / hx, cy[2] / hy),
        comb(cx[3], cy[3]),
        comb(cx[4] / hx, cy[4] / hy),
    )


def call(F, tire, **kw):
    args = {"psi_dot": 0.0, "Omega": 0.0, "gamma": 0.0, "Fz": tire.FzN, "psie": 0.0}
    args.update({"rD": tire.r0, "L": 0.1, "sxN": 0.0, "syN": 0.0, "p": tire_vector(tire)})
    args.update(kw)
    out = F(**args)
    return {k: float(v) for k, v in out.items()}


@pytest.mark.parametrize("psi_dot", [0.3, -0.02, 1e-3])
def test_steady_bore_torque_of_the_paper_tire_by_hand(psi_dot):
    tire = paper_tire()
    out = call(bore_function(tire), tire, psi_dot=psi_dot, L=0.116)
    RB = (0.116 + 0.2) / 6  # 2/3 * (L/2 + b/2)/2 with the assumed width b = 0.2 m
    sB = -RB * psi_dot / 0.05  # Omega = 0: vTB = vN
    F = cubic_reference(abs(sB), 100_000.0, 3200.0, 0.1, 3100.0, 0.4)  # isotropic tire
    assert out["RB"] == pytest.approx(RB, rel=1e-15)
    assert out["sB"] == pytest.approx(sB, rel=1e-14)
    assert out["Mb_steady"] == pytest.approx(RB * F * math.copysign(1, sB), rel=1e-12)


@pytest.mark.parametrize("q", [0.5, 1.0, 1.7])
def test_steady_bore_torque_of_a_rolling_cambered_hmmwv_tire_by_hand(q):
    tire = load_tire("hmmwv")
    Fz, Omega, gamma, rD, L, psi_dot = q * tire.FzN, 12.0, 0.04, 0.45, 0.14, 0.1
    kw = {"psi_dot": psi_dot, "Omega": Omega, "gamma": gamma, "Fz": Fz, "rD": rD, "L": L}
    out = call(bore_function(tire), tire, **kw)
    RB = (L + 0.3175) / 6  # the tire width of the set as the patch width
    omega_n = psi_dot - Omega * math.sin(gamma)
    sB = -RB * omega_n / (rD * Omega + 0.05)
    F = cubic_reference(abs(sB), *hmmwv_bore_characteristic(Fz))
    assert out["sB"] == pytest.approx(sB, rel=1e-14)
    assert out["Mb_steady"] == pytest.approx(RB * F * math.copysign(1, sB), rel=1e-12)


def test_bore_slip_joins_the_force_slips_in_the_generalized_slip_by_hand():
    tire = load_tire("hmmwv")
    sxN, syN, psi_dot, L = 0.03, -0.08, -0.2, 0.13
    out = call(bore_function(tire), tire, psi_dot=psi_dot, sxN=sxN, syN=syN, L=L)
    RB = (L + 0.3175) / 6
    sB = -RB * psi_dot / 0.05
    s = math.sqrt(sxN**2 + syN**2 + sB**2)  # the direction stays that of (sxN, syN)
    F = cubic_reference(s, *hmmwv_bore_characteristic(tire.FzN, sxN**2 / (sxN**2 + syN**2)))
    assert out["s"] == pytest.approx(s, rel=1e-14)
    assert out["Mb_steady"] == pytest.approx(RB * F / s * sB, rel=1e-12)


def test_deflection_settles_at_the_steady_torque_and_decays_at_stand_still():
    tire = load_tire("hmmwv")
    F = bore_function(tire)
    steady = call(F, tire, psi_dot=0.05, Omega=3.0, rD=0.45)
    # dpsie = 0 where c_psi*psie = Mb_steady: then Mb = Mb_steady (the steady state)
    held = call(F, tire, psi_dot=0.05, Omega=3.0, rD=0.45, psie=steady["Mb_steady"] / 1820.0)
    assert abs(held["dpsie"]) < 1e-12
    assert held["Mb"] == pytest.approx(steady["Mb_steady"], rel=1e-12)
    # stand-still: T_psi*dpsie = -psie with T_psi = d_psi/c_psi + RB^2*dF0/(vN*c_psi)
    RB = (0.1 + 0.3175) / 6
    dF0 = hmmwv_bore_characteristic(tire.FzN)[0]
    T = 36.8 / 1820.0 + RB**2 * dF0 / (0.05 * 1820.0)
    rest = call(F, tire, psie=0.01)
    assert rest["dpsie"] == pytest.approx(-0.01 / T, rel=1e-12)
    assert rest["Mb"] == pytest.approx(1820.0 * 0.01 + 36.8 * rest["dpsie"], rel=1e-14)


SINGULAR = [
    {"Omega": 0.0, "psi_dot": 0.0},
    {"Omega": 0.0, "psi_dot": 0.0, "psie": 0.0, "Fz": 0.0},
    {"Omega": 0.0, "psi_dot": 0.3, "Fz": 0.0},
    {"Omega": 5.0, "psi_dot": 0.0, "gamma": 0.0},
    {"Omega": 0.0, "psi_dot": 0.0, "sxN": 0.0, "syN": 0.0, "L": 0.0},
]


@pytest.mark.parametrize("name", ["paper", "hmmwv"])
@pytest.mark.parametrize("point", SINGULAR)
def test_values_and_jacobians_are_finite_at_the_singular_states(name, point):
    tire = load_tire(name)
    F = bore_function(tire)
    values = {"psie": 0.01, "rD": tire.r0, "L": 0.1, "Fz": tire.FzN, "gamma": 0.0}
    values.update({"sxN": 0.0, "syN": 0.0, **point})
    x = ca.SX.sym("x", len(BORE_INPUTS) - 1)
    p = ca.SX.sym("p", tire_vector(tire).size)
    out = ca.vertcat(*F(*ca.vertsplit(x), p))
    J = ca.Function("J", [x, p], [out, ca.jacobian(out, ca.vertcat(x, p))])
    x0 = [values.get(n, 0.0) for n in BORE_INPUTS[:-1]]
    v, jac = (np.array(a) for a in J(x0, tire_vector(tire)))
    assert np.all(np.isfinite(v)) and np.all(np.isfinite(jac))


def fd_jacobian(f, x, h):
    cols = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = h[i]
        cols.append((f(x + e) - f(x - e)) / (2 * h[i]))
    return np.column_stack(cols)


@pytest.mark.parametrize("name", ["paper", "hmmwv", "suv-converted"])
def test_jacobian_against_central_differences(name):
    tire = load_tire(name)
    F = bore_function(tire)
    p0 = tire_vector(tire)
    x = ca.SX.sym("x", len(BORE_INPUTS) - 1)
    p = ca.SX.sym("p", p0.size)
    out = ca.vertcat(*F(*ca.vertsplit(x), p))
    z = ca.vertcat(x, p)
    G = ca.Function("G", [z], [out])
    J = ca.Function("J", [z], [ca.jacobian(out, z)])
    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(6):
        x0 = np.array(
            [
                rng.uniform(-0.5, 0.5),  # psi_dot
                rng.uniform(-20, 20),  # Omega
                rng.uniform(-0.05, 0.05),  # gamma
                rng.uniform(0.6, 1.6) * tire.FzN,
                rng.uniform(-0.05, 0.05),  # psie
                0.95 * tire.r0,
                rng.uniform(0.08, 0.16),  # L
                rng.uniform(-0.2, 0.2),  # sxN
                rng.uniform(-0.2, 0.2),  # syN
            ]
        )
        z0 = np.concatenate([x0, p0])
        h = 1e-6 * np.maximum(np.abs(z0), 1e-3)
        exact = np.array(J(z0))
        fd = fd_jacobian(lambda z: np.array(G(z)).ravel(), z0, h)
        scale = np.maximum(np.abs(exact), np.abs(fd)).max(axis=1, keepdims=True) + 1e-12
        worst = max(worst, float(np.max(np.abs(exact - fd) / scale)))
    print(f"{name}: worst relative Jacobian error {worst:.2e}")
    assert worst < 1e-5, worst


def test_bore_function_names_and_errors():
    tire = load_tire("hmmwv")
    F = bore_function(tire)
    assert F.name() == "tmeasy_bore"
    assert tuple(F.name_in()) == BORE_INPUTS and tuple(F.name_out()) == BORE_OUTPUTS
    with pytest.raises(ParameterError, match="c_psi = None: the bore torque needs") as err:
        bore_function(replace(tire, c_psi=None, assumed=("d_psi",)))
    assert "gives 1822" in str(err.value)  # the estimate (cy*L^2 + cx*b^2)/12, see below
    with pytest.raises(ParameterError, match="kind"):
        bore_function(tire, "DM")


def test_patch_length_and_torsion_estimate_by_hand():
    tire = load_tire("hmmwv")
    # FzS = a1*dz + a2*dz^2 with cz1 = cz2 = 411121 N/m: a1 = 411121, a2 = 0 -> dz = Fz/a1
    dz = 8562.8266 / 411121.0
    L = 2 * math.sqrt(0.4699 * 0.5 * dz)
    assert patch_length_at(tire, tire.FzN) == pytest.approx(L, rel=1e-14)
    c_psi = (164448.37 * L**2 + 185004.42 * 0.3175**2) / 12
    d_psi = (3488.0 * L**2 + 3700.0 * 0.3175**2) / 12
    assert torsion_estimate(tire) == pytest.approx((c_psi, d_psi), rel=1e-14)
    assert (tire.c_psi, tire.d_psi) == pytest.approx((c_psi, d_psi), rel=5e-3)  # 3 digits
    paper = paper_tire()
    assert patch_length_at(paper, 4 * paper.FzN) == pytest.approx(2 * 0.116, rel=1e-15)
    assert (paper.c_psi, paper.d_psi) == pytest.approx(torsion_estimate(paper), rel=5e-3)
    with pytest.raises(ParameterError, match="patch_length = None"):
        patch_length_at(replace(paper, patch_length=None, assumed=()), paper.FzN)
    with pytest.raises(ParameterError, match="Fz = -1"):
        patch_length_at(paper, -1.0)


def test_assumed_values_are_named_and_checked():
    for name in ("paper", "hmmwv", "hmmwv-converted", "suv-converted"):
        assert {"c_psi", "d_psi"} <= set(load_tire(name).assumed)
    tire = paper_tire()
    with pytest.raises(ParameterError, match="assumed = 'wings': is not a field"):
        replace(tire, assumed=("wings",))
    with pytest.raises(ParameterError, match="assumed = 'dFy0': names a field the tire"):
        replace(tire, assumed=("dFy0",))
    with pytest.raises(ParameterError, match="must not repeat"):
        replace(tire, assumed=("cx", "cx"))
    with pytest.raises(ParameterError, match="must be a list of field names"):
        replace(tire, assumed="cx")
    assert replace(tire, assumed=["cx"]).assumed == ("cx",)


@pytest.mark.parametrize("convention", ["paper", "chrono8"])
def test_bore_characteristic_without_bore_slip_is_the_forces(convention):
    """At sB = 0 the bore's characteristic is the forces' own, in either convention
    (it used to keep the cubic shape and skip the repair under chrono8)."""
    import dataclasses

    from tmeasy_sym.model.bore import bore_characteristic
    from tmeasy_sym.model.combined import generalized_characteristic, load_ratio
    from tmeasy_sym.params.layout import TireValues
    from tmeasy_sym.params.tires import load_tire

    tire = dataclasses.replace(load_tire("hmmwv"), convention=convention)
    tv = TireValues.numeric(tire)
    q = load_ratio(tv, 1.3 * tire.FzN)
    for sxN, syN in [(0.05, 0.02), (0.3, -0.1), (1.2, 0.4)]:
        a = [float(v) for v in bore_characteristic(tv, sxN, syN, 0.0, q)]
        b = [float(v) for v in generalized_characteristic(tv, sxN, syN, q)]
        assert a == pytest.approx(b, rel=1e-14)

"""First-order deflection dynamics (docs/model/dynamics.md, paper eqs. 20-25)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from tests import reference as ref
from tmeasy_sym.model.dynamics import standstill_time_constants, tire_state_derivatives
from tmeasy_sym.model.functions import tire_function, tire_vector
from tmeasy_sym.params.layout import TireValues


def deflection_integrator(tire, vx, vy, Omega, Fz, rD, t_end):
    """IDAS over the deflections alone at fixed contact velocities."""
    e = ca.SX.sym("e", 2)
    out = tire_state_derivatives(TireValues.numeric(tire), vx, vy, Omega, Fz, e[0], e[1], rD)
    dae = {"x": e, "ode": ca.vertcat(out["dxe"], out["dye"])}
    opts = {"reltol": 1e-12, "abstol": 1e-14, "max_num_steps": 100000}
    return ca.integrator("I", "idas", dae, 0.0, t_end, opts)


@pytest.mark.parametrize(
    ("vx", "vy", "Omega"),
    [(20.0, 0.0, 60.0), (20.0, 1.0, 70.0), (5.0, -0.5, 18.0), (1.0, 0.3, 0.0), (-3.0, 0.2, -9.0)],
)
def test_constant_slip_settles_to_the_steady_state_force(hmmwv, vx, vy, Omega):
    tire, rD, Fz = hmmwv, 0.45, 1.3 * hmmwv.FzN
    F = tire_function(tire)
    p = tire_vector(tire)
    # slips and steady-state forces from the independent reference (eqs. 4-6, 19)
    rates = ref.tire_rates(tire, vx, vy, Omega, Fz, 0.0, 0.0, rD)
    Fx_ss, Fy_ss = ref.steady_forces(tire, rates.sxN, rates.syN, Fz)
    e = np.array(deflection_integrator(tire, vx, vy, Omega, Fz, rD, 5.0)(x0=[0.0, 0.0])["xf"])
    settled = F(vx=vx, vy=vy, Omega=Omega, Fz=Fz, xe=e[0], ye=e[1], rD=rD, p=p)
    scale = max(abs(Fx_ss), abs(Fy_ss))
    assert float(settled["Fx"]) == pytest.approx(Fx_ss, rel=1e-6, abs=1e-6 * scale)
    assert float(settled["Fy"]) == pytest.approx(Fy_ss, rel=1e-6, abs=1e-6 * scale)


@pytest.mark.parametrize("which", ["paper", "hmmwv"])
def test_standstill_deflection_decays_with_the_time_constant(which, tire, hmmwv):
    tire = tire if which == "paper" else hmmwv
    tv = TireValues.numeric(tire)
    # at s = 0 the direction weights are 1/2, 1/2: dF0 of the combined characteristic
    if tire.has_axis("y"):
        hx, hy = ref.hx_hy(tire, tire.FzN)
        dF0 = np.sqrt(0.5 * (tire.dFx0 * hx) ** 2 + 0.5 * (tire.dFy0 * hy) ** 2)
    else:
        dF0 = tire.dFx0
    Tx, Ty = (float(T) for T in standstill_time_constants(tv, dF0))
    assert Tx == pytest.approx(tire.dx / tire.cx + dF0 / (tire.vN * tire.cx), rel=1e-15)
    for T, x0 in ((Tx, [0.01, 0.0]), (Ty, [0.0, 0.01])):
        e = np.array(deflection_integrator(tire, 0.0, 0.0, 0.0, tire.FzN, 0.3, T)(x0=x0)["xf"])
        assert float(np.max(np.abs(e))) / 0.01 == pytest.approx(np.exp(-1.0), rel=1e-3)


def test_paper_time_constant_value(tire):
    # Tx = 1500/180000 + 100000/(0.05*180000) = 11.1194 s (eq. 25)
    Tx, _ = standstill_time_constants(TireValues.numeric(tire), tire.dFx0)
    assert float(Tx) == pytest.approx(11.119444444444444, rel=1e-14)

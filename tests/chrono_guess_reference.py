"""An independent transcription of Project Chrono 8's engineer's guess, for the tests.

Written from reading ``ChTMeasyTire::GuessPassCar70Par`` and
``ChTMeasyTire::GuessTruck80Par`` (the overloads that take the tire load in
N) in ``src/chrono_vehicle/wheeled_vehicle/tire/ChTMeasyTire.cpp`` of
projectchrono/chrono before the 2023 rewrite (release 8.0.0; BSD-3 licence),
and the header's ``SetVerticalStiffness(Cz)`` = ``SetVerticalStiffness(Cz,
Cz)``, in Chrono's own shape: the characteristic in kN as Chrono keeps it
(``m_TMeasyCoeff``), turned into N at the end as its
``ExportParameterFile`` does.  ``tire_mass`` plays the tire class's
``GetTireMass()``.  Nothing here imports ``tmeasy_sym``.
"""

from __future__ import annotations

import math

KN2N = 1000.0
N2KN = 0.001


def _common(tire_load, tire_width, ratio, rim_dia, pinfl_li, pinfl_use, damping_ratio, mass):
    """The part both of Chrono's guesses share (coefficient names as Chrono's)."""
    secth = tire_width * ratio
    defl_max = 0.16 * secth
    pn = 0.5 * tire_load * (pinfl_use / pinfl_li) ** 0.8
    CZ = tire_load / defl_max
    cx = 0.9 * CZ
    cy = 0.8 * CZ
    return {
        "pn": pn,
        "pn_max": 3.5 * pn,
        "width": tire_width,
        "unloaded_radius": secth + rim_dia / 2.0,
        "mu_0": 0.8,
        "cz_1": CZ,
        "cz_2": CZ,
        "dz": 2.0 * damping_ratio * math.sqrt(CZ * mass),
        "rrcoeff_pn": 0.015,
        "rrcoeff_p2n": 0.015,
        "rdynco_pn": 0.375,
        "rdynco_p2n": 0.75,
        "cx": cx,
        "dx": damping_ratio * math.sqrt(cx * mass),
        "cy": cy,
        "dy": damping_ratio * math.sqrt(cy * mass),
    }


def _kn(c, per_pn, per_p2n):
    """Chrono's ``X_pn = a * pn * N2kN`` and ``X_p2n = b * 2.0 * pn * N2kN`` [kN]."""
    return per_pn * c["pn"] * N2KN, per_p2n * 2.0 * c["pn"] * N2KN


def guess_pass_car_70(
    tire_load, tire_width, ratio, rim_dia, pinfl_li=1.0, pinfl_use=1.0, damping_ratio=0.5, *, mass
):
    """Chrono's ``GuessPassCar70Par(double tireLoad, ...)``: its coefficients, forces in N."""
    c = _common(tire_load, tire_width, ratio, rim_dia, pinfl_li, pinfl_use, damping_ratio, mass)
    c["dfx0_pn"], c["dfx0_p2n"] = _kn(c, 18.6758, 20.1757)
    c["fxm_pn"], c["fxm_p2n"] = _kn(c, 1.1205, 1.072)
    c["fxs_pn"], c["fxs_p2n"] = _kn(c, 0.8766, 0.8245)
    c["sxm_pn"], c["sxm_p2n"], c["sxs_pn"], c["sxs_p2n"] = 0.17, 0.15, 0.9, 0.95
    c["dfy0_pn"], c["dfy0_p2n"] = _kn(c, 14.9858, 10.0505)
    c["fym_pn"], c["fym_p2n"] = _kn(c, 1.0084, 0.90003)
    c["fys_pn"], c["fys_p2n"] = _kn(c, 0.83941, 0.76782)
    c["sym_pn"], c["sym_p2n"], c["sys_pn"], c["sys_p2n"] = 0.18197, 0.24472, 0.82534, 0.91309
    c["nto0_pn"], c["synto0_pn"], c["syntoE_pn"] = 0.178, 0.19107, 0.82534
    c["nto0_p2n"], c["synto0_p2n"], c["syntoE_p2n"] = 0.19, 0.25695, 0.91309
    return _in_newton(c)


def guess_truck_80(
    tire_load, tire_width, ratio, rim_dia, pinfl_li=1.0, pinfl_use=1.0, damping_ratio=0.5, *, mass
):
    """Chrono's ``GuessTruck80Par(double tireLoad, ...)``: its coefficients, forces in N."""
    c = _common(tire_load, tire_width, ratio, rim_dia, pinfl_li, pinfl_use, damping_ratio, mass)
    c["dfx0_pn"], c["dfx0_p2n"] = _kn(c, 17.6866, 13.8046)
    c["fxm_pn"], c["fxm_p2n"] = _kn(c, 0.88468, 0.7479)
    c["fxs_pn"], c["fxs_p2n"] = _kn(c, 0.54397, 0.50365)
    c["sxm_pn"], c["sxm_p2n"], c["sxs_pn"], c["sxs_p2n"] = 0.12, 0.15, 0.9, 0.95
    c["dfy0_pn"], c["dfy0_p2n"] = _kn(c, 5.948, 5.506)
    c["fym_pn"], c["fym_p2n"] = _kn(c, 0.77253, 0.73048)
    c["fys_pn"], c["fys_p2n"] = _kn(c, 0.71139, 0.66823)
    c["sym_pn"], c["sym_p2n"], c["sys_pn"], c["sys_p2n"] = 0.38786, 0.38786, 0.82534, 0.91309
    c["nto0_pn"], c["synto0_pn"], c["syntoE_pn"] = 0.178, 0.40726, 0.82534
    c["nto0_p2n"], c["synto0_p2n"], c["syntoE_p2n"] = 0.19, 0.40726, 0.91309
    return _in_newton(c)


def _in_newton(c):
    """The kN coefficients in N, as ``ExportParameterFile`` writes them."""
    for key in list(c):
        if key.startswith(("dfx0", "fxm", "fxs", "dfy0", "fym", "fys")):
            c[key] *= KN2N
    return c

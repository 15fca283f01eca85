"""Mz(sy) of tmeasy-sym against Chrono 8's trail, and the Jacobian checks of the moments.

Usage::

    python tools/compare_trail_chrono.py

For each built-in Chrono set (hmmwv, hmmwv-converted, suv-converted) the
aligning torque of ``tire_moment_function`` in steady free rolling (the
lateral deflection at its steady state, so Fy is the steady slip force) is
compared with Chrono 8's ``ChTMeasyTire`` equations, transcribed below from
reading them: ``plen = 2*sqrt(r0*depth)`` with Chrono's vertical force
``(a1 + 2*a2*depth)*depth``, ``levN = tmy_tireoff(sy, nto0, synto0, syntoE)``
with the values linear in Fz and ``Mz = -plen*levN*Fy`` at the same Fy and
the same physical slip sy.  Printed: the largest |difference| in N m and
relative to the largest |Mz| of the set, on 485 slips (four inside the
smoothing band |sy| < eps_s, where the smoothed |sy| differs) x 4 loads.
Then the symbolic Jacobians of Mz, Mx, My against central finite
differences at random states (largest relative error).
"""

from __future__ import annotations

import math

import numpy as np

from tmeasy_sym.model.functions import tire_moment_function, tire_vector
from tmeasy_sym.params.tires import load_tire

SETS = ("hmmwv", "hmmwv-converted", "suv-converted")
#: 481 slips in [-1.2, 1.2] and four inside the smoothing band |sy| < eps_s = 1e-4
SLIPS = np.concatenate([np.linspace(-1.2, 1.2, 481), [-5e-5, -2e-5, 2e-5, 5e-5]])
LOADS = (0.5, 1.0, 1.5, 2.0)  # times FzN
OMEGA, RD = 40.0, 0.45


def chrono_tireoff(sy, nto0, synto0, syntoE):
    """Chrono 8's ChTMeasyTire::tmy_tireoff, transcribed."""
    sy_a = abs(sy)
    syntoE_loc = max(syntoE, synto0)
    if sy_a >= syntoE_loc:
        return 0.0
    wf = synto0 / syntoE_loc
    if sy_a <= synto0:
        sy_n = sy_a / synto0
        nto1 = nto0 * (1.0 - sy_n)
        nto2 = nto0 * (1.0 - (3.0 - 2.0 * sy_n) * sy_n * sy_n)
        return (1.0 - wf) * nto1 + wf * nto2
    sy_n = (syntoE_loc - sy_a) / (syntoE_loc - synto0)
    return -nto0 * (1.0 - wf) * (sy_a - synto0) / synto0 * sy_n * sy_n


def chrono_depth(tire, Fz):
    """Depth with Chrono's Fn = cz*depth, cz = a1 + 2*a2*depth (SetVerticalStiffness)."""
    a1 = math.sqrt(2 * tire.cz1**2 - tire.cz2**2)
    a2 = (tire.cz2**2 - tire.cz1**2) / (4 * tire.FzN)
    if a2 == 0:
        return Fz / a1
    return (-a1 + math.sqrt(a1 * a1 + 8 * a2 * Fz)) / (4 * a2)


def interp_l(tire, name, Fz):
    """Chrono's InterpL: y1 + (y2 - y1)*(Fz/pn - 1)."""
    y1, y2 = getattr(tire, name), getattr(tire, name + "_2")
    return y1 + (y2 - y1) * (Fz / tire.FzN - 1.0)


def hy_of(tire, Fz):
    x, y = tire.characteristic_at("x", Fz), tire.characteristic_at("y", Fz)
    rx, ry = x[1] / x[0], y[1] / y[0]
    return y[2] / (x[2] + y[2]) + ry / (rx + ry)


def compare(name: str) -> tuple[float, float]:
    tire = load_tire(name)
    F, p = tire_moment_function(tire), tire_vector(tire)
    worst, largest = 0.0, 0.0
    for k in LOADS:
        Fz = k * tire.FzN
        hy = hy_of(tire, Fz)
        L = 2.0 * math.sqrt(tire.r0 * chrono_depth(tire, Fz))
        trail = [interp_l(tire, n, Fz) for n in ("nL0", "sy0", "syE")]
        for sy in SLIPS:
            vy = -sy * (RD * OMEGA + tire.vN / hy)  # hy*syN = sy
            args = dict(vx=RD * OMEGA, vy=vy, Omega=OMEGA, Fz=Fz, xe=0.0, gamma=0.0, rD=RD)
            first = F(**args, ye=0.0, p=p)
            # steady lateral deflection: dye = 0 at ye = f*syN/cy, so Fy = f*syN
            Fy0 = float(first["Fy"]) - tire.dy * float(first["dye"])
            ye = _steady_ye(F, args, p, tire, Fy0)
            out = F(**args, ye=ye, p=p)
            Fy = float(out["Fy"])
            ours = float(out["Mz"])
            chrono = -L * chrono_tireoff(sy, *trail) * Fy
            worst = max(worst, abs(ours - chrono))
            largest = max(largest, abs(chrono))
    return worst, worst / largest


def _steady_ye(F, args, p, tire, guess):
    """ye with dye = 0 (Newton on the affine dye(ye))."""
    ye = guess / tire.cy
    for _ in range(3):
        d0 = float(F(**args, ye=ye, p=p)["dye"])
        d1 = float(F(**args, ye=ye + 1e-6, p=p)["dye"])
        ye -= d0 * 1e-6 / (d1 - d0)
    return ye


def jacobian_check(name: str, n: int = 40) -> dict:
    """Largest relative error of d(Mz, Mx, My)/d(inputs) against central differences."""
    import casadi as ca

    tire = load_tire(name)
    F, p = tire_moment_function(tire), tire_vector(tire)
    x = ca.SX.sym("x", 8)
    out = F(*[x[i] for i in range(8)], p)
    y = ca.vertcat(out[2], out[3], out[4])
    J = ca.Function("J", [x], [y, ca.jacobian(y, x)])
    rng = np.random.default_rng(7)
    errors = {"Mz": 0.0, "Mx": 0.0, "My": 0.0}
    for _ in range(n):
        z = np.array(
            [
                rng.uniform(-30, 30),
                rng.uniform(-3, 3),
                rng.uniform(-90, 90),
                rng.uniform(0.4, 1.9) * tire.FzN,
                rng.uniform(-0.02, 0.02),
                rng.uniform(-0.02, 0.02),
                rng.uniform(-0.08, 0.08),
                rng.uniform(0.42, 0.47),
            ]
        )
        exact = np.array(J(z)[1])
        h = 1e-5 * np.maximum(np.abs(z), 1e-2)
        approx = np.column_stack(
            [
                (np.array(J(z + h[i] * e)[0]) - np.array(J(z - h[i] * e)[0])).ravel() / (2 * h[i])
                for i, e in enumerate(np.eye(8))
            ]
        )
        scale = np.abs(exact).max(axis=1) + 1e-12
        rel = (np.abs(exact - approx).max(axis=1)) / scale
        for key, r in zip(errors, rel, strict=True):
            errors[key] = max(errors[key], float(r))
    return errors


def main() -> None:
    print("Mz(sy) against Chrono 8's trail (485 slips in [-1.2, 1.2] x Fz/FzN in 0.5..2):")
    for name in SETS:
        worst, rel = compare(name)
        print(f"  {name:16s} max |dMz| = {worst:.3e} N m  ({rel:.3e} of max |Mz|)")
    print("Jacobians of Mz, Mx, My against central differences (40 random states,")
    print("max over entries of |J - J_fd| / max|row of J|):")
    for name in SETS:
        errors = jacobian_check(name)
        print("  " + f"{name:16s} " + "  ".join(f"{k} {v:.1e}" for k, v in errors.items()))


if __name__ == "__main__":
    main()

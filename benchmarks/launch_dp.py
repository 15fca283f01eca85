"""The standing start by dynamic programming on (v, xe, sxN): a global check of the OCP.

``ocp.problems.launch.tire_dynamics_bound`` frees the wheel speed (no torque
limit, no inertia).  This script keeps the wheel: the states v, xe and the
wheel's modified slip sxN (Omega from it by the model's own slip), the
control TD on a grid within +-TDmax, the model's own equations (the quarter
car of ``ocp.problems.launch.problem.launch_model``), explicit Euler steps,
trilinear interpolation of the value.  Over the first ``--horizon`` seconds
it finds the least loss L = int (T - t)*(a_grip - a) dt from rest; the
distance of any launch is at most a_grip*T^2/2 - L (a <= a_grip on the
table, checked), up to the grid.  Being a search over a grid of every
state, it does not depend on a start as the OCP does: where it agrees with
the OCP's answer, that answer is the global optimum within the grid's
accuracy, which the refinements ``--grid`` measure.

    python benchmarks/launch_dp.py --tdmax 1500
    python benchmarks/launch_dp.py --tdmax 1500 --speeds 120 --deflections 80 --slips 60

It prints the OCP's answer (``solve_launch``, default mesh), the programme's
distance and their ratio.  A few minutes at the default grid on one core.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

import tmeasy_sym as tm
from ocp.problems.launch.problem import LaunchProblem, launch_bound
from ocp.problems.launch.solve import solve_launch
from ocp.problems.launch.tire_bound import BoundGrid, grids
from tmeasy_sym.params.sets import paper_quarter_car


def programme(args) -> dict:
    tire, car = tm.load_tire(args.tire), paper_quarter_car()
    problem = LaunchProblem(time=args.time, TDmax=args.tdmax, slope_deg=args.slope_deg)
    bound = launch_bound(problem, tire, car)
    grid = BoundGrid(
        speeds=args.speeds,
        deflections=args.deflections,
        slips=args.slips,
        step=args.step,
        horizon=args.horizon,
    )
    g = grids(problem, tire, car, grid, args.time, bound)
    f, p, vg, xg, sg, Omt = g.model, g.p, g.speeds, g.deflections, g.slips, g.omega
    T, t1, K, dt, xe0 = args.time, g.t1, g.steps, g.dt, g.xe0
    ug = np.linspace(-args.tdmax, args.tdmax, args.torques)
    # transitions of every (v, xe, sxN, TD)
    shape = (vg.size, xg.size, sg.size, ug.size)
    VV = np.broadcast_to(vg[:, None, None, None], shape).ravel()
    XX = np.broadcast_to(xg[None, :, None, None], shape).ravel()
    OO = np.broadcast_to(Omt[:, None, :, None], shape).ravel()
    UU = np.broadcast_to(ug[None, None, None, :], shape).ravel()
    m = VV.size
    chunk = 1 << 20  # the model evaluated in pieces: memory O(chunk)
    fm = f.map(chunk)
    sm = g.slip.map(chunk)
    a, rate_x, rate_om = np.empty(m), np.empty(m), np.empty(m)
    for lo in range(0, m, chunk):
        hi = min(lo + chunk, m)
        pad = chunk - (hi - lo)
        block = [np.pad(z[lo:hi], (0, pad)) for z in (VV, OO, XX, UU)]
        X = np.vstack([np.zeros(chunk), block[0], block[1], block[2]])
        xd = np.array(fm(X, block[3][None, :], p)[0])
        a[lo:hi], rate_om[lo:hi], rate_x[lo:hi] = (
            xd[1, : hi - lo],
            xd[2, : hi - lo],
            xd[3, : hi - lo],
        )
    a_ref = max(bound.a_grip, float(a.max()))
    vn = np.clip(VV + dt * a, vg[0], vg[-1])
    xn = np.clip(XX + dt * rate_x, xg[0], xg[-1])
    on = np.maximum(OO + dt * rate_om, 0.0)  # the brake would hold a wheel at rest
    sn = np.empty(m)
    for lo in range(0, m, chunk):
        hi = min(lo + chunk, m)
        pad = chunk - (hi - lo)
        out = sm(np.pad(on[lo:hi], (0, pad)), np.pad(vn[lo:hi], (0, pad)))
        sn[lo:hi] = np.array(out).ravel()[: hi - lo]
    sn = np.clip(sn, sg[0], sg[-1])
    del rate_x, rate_om, on
    excess = ((a_ref - a) * dt).reshape(shape).astype(np.float64)

    def cell(grid, x):
        i = np.clip(np.searchsorted(grid, x, side="right") - 1, 0, grid.size - 2)
        return i, (x - grid[i]) / (grid[i + 1] - grid[i])

    (i, wi), (j, wj), (k, wk) = cell(vg, vn), cell(xg, xn), cell(sg, sn)
    nx, ns = xg.size, sg.size
    corners = []
    for di, fi in ((0, 1 - wi), (1, wi)):
        for dj, fj in ((0, 1 - wj), (1, wj)):
            for dk, fk in ((0, 1 - wk), (1, wk)):
                idx = ((i + di) * nx + (j + dj)) * ns + (k + dk)
                corners.append((idx.astype(np.int32), (fi * fj * fk).astype(np.float32)))
    value = np.zeros(vg.size * nx * ns)
    t0 = time.perf_counter()
    for step in range(K - 1, -1, -1):
        weight = max(T - (step + 0.5) * dt, 0.0)
        nxt = sum(w * value[idx] for idx, w in corners).reshape(shape)
        value = (weight * excess + nxt).min(axis=3).ravel()
    dp_time = time.perf_counter() - t0
    # the start: v = 0, xe = xe0, sxN = 0 (the wheel at rest)
    v0 = value.reshape(vg.size, nx, ns)[0]
    k0 = int(np.searchsorted(sg, 0.0))
    L = float(np.interp(xe0, xg, v0[:, k0]))
    return {
        "tire": args.tire,
        "slope_deg": args.slope_deg,
        "time_s": T,
        "TDmax": args.tdmax,
        "grid": [vg.size, nx, ns, ug.size, dt, t1],
        "point_mass_m": bound.distance_m,
        "a_ref": a_ref,
        "loss_m": L,
        "dp_distance_m": min(bound.distance_m, 0.5 * a_ref * T**2 - L),
        "dp_seconds": dp_time,
        "problem": problem,
        "tire_set": tire,
        "car": car,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tire", default="paper")
    ap.add_argument("--slope-deg", type=float, default=0.0)
    ap.add_argument("--time", type=float, default=2.0)
    ap.add_argument("--tdmax", type=float, default=1500.0)
    ap.add_argument("--speeds", type=int, default=80)
    ap.add_argument("--deflections", type=int, default=50)
    ap.add_argument("--slips", type=int, default=40)
    ap.add_argument("--torques", type=int, default=21)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--horizon", type=float, default=0.5)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    out = programme(args)
    r = solve_launch(out.pop("problem"), tire=out.pop("tire_set"), car=out.pop("car"))
    out["ocp_distance_m"] = r.distance_m
    out["ocp_replay_m"] = r.replay_distance_m
    out["ocp_over_dp"] = r.distance_m / out["dp_distance_m"]
    if args.json:
        print(json.dumps(out))
    else:
        for key, value in out.items():
            print(f"{key:>16}: {value}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

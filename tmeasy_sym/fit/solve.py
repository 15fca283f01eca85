"""The least-squares problem of a fit and its IPOPT solution (docs/model/fit.md)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import SolverError
from ..model.moments import dynamic_radius, static_deflection
from ..params.parameters import TireParameters
from .data import FitData
from .model import MARGIN, point_function, rule_expressions, scaled_values

#: IPOPT's options of a fit.
IPOPT_OPTIONS = {
    "ipopt.print_level": 0,
    "ipopt.tol": 1e-8,
    "ipopt.acceptable_tol": 1e-7,
    "ipopt.max_iter": 500,
    "ipopt.sb": "yes",
    "print_time": False,
}


#: Largest ratio of a fitted value to its starting value.
Z_MAX = 20.0


@dataclass(frozen=True, slots=True)
class Residuals:
    """Where each residual comes from: quantity, group kind, load, row."""

    quantity: np.ndarray
    kind: np.ndarray
    load: np.ndarray
    row: np.ndarray
    scale: np.ndarray  # the peak [N] or [N m] of the group
    weight: np.ndarray  # 1/sqrt(rows of the group)


def residual_layout(data: FitData) -> Residuals:
    """One residual per finite value: Fx on pure_x and combined rows, Fy and Mz on pure_y and
    combined rows; each scaled by its quantity's pure-slip peak at that load and weighted
    so that every (quantity, kind, load) group counts alike."""
    pure_of = {"Fx": "pure_x", "Fy": "pure_y", "Mz": "pure_y"}
    cols = {k: [] for k in ("quantity", "kind", "load", "row", "scale", "weight")}
    for q in data.quantities():
        values = data.values[q]
        for Fz in data.loads:
            at = (data.load == Fz) & np.isfinite(values)
            pure = at & (data.kind == pure_of[q])
            peak_rows = pure if pure.any() else at
            if not peak_rows.any():
                continue
            peak = float(np.max(np.abs(values[peak_rows])))
            if not peak > 0:
                continue
            for kind, rows in (("pure", pure), ("combined", at & (data.kind == "combined"))):
                idx = np.flatnonzero(rows)
                if idx.size == 0:
                    continue
                cols["quantity"] += [q] * idx.size
                cols["kind"] += [kind] * idx.size
                cols["load"] += [Fz] * idx.size
                cols["row"] += list(idx)
                cols["scale"] += [peak] * idx.size
                cols["weight"] += [1.0 / np.sqrt(idx.size)] * idx.size
    return Residuals(*(np.array(cols[k]) for k in cols))


def radius_residuals(template: TireParameters, names, z, data: FitData):
    """(model rD - Magic Formula Re)/r0 at the fit's loads, or None without the file's data.

    Re = R0 - (Fz0/cz)*(DREFF*atan(BREFF*rho) + FREFF*rho), rho = Fz/Fz0 (MF 5.2's
    effective rolling radius with a linear vertical spring).
    """
    v = data.vertical
    if "rD_weight" not in names or not {"BREFF", "DREFF", "FREFF", "cz"} <= set(v):
        return None, None
    tv, _ = scaled_values(template, names, z)
    loads = np.linspace(min(data.loads), max(data.loads), 9)
    out, target = [], []
    for Fz in loads:
        rho = Fz / v["Fz0"]
        Re = v["r0"] - v["Fz0"] / v["cz"] * (
            v["DREFF"] * np.arctan(v["BREFF"] * rho) + v["FREFF"] * rho
        )
        rS = tv["r0"] - static_deflection(tv, Fz)
        out.append((dynamic_radius(tv, rS, Fz) - Re) / v["r0"] * 100.0 / np.sqrt(loads.size))
        target.append(Re)
    return ca.vertcat(*out), np.array(target)


@dataclass(frozen=True, slots=True)
class Solution:
    """The optimum: scaled values ``z``, residual Jacobian, solver statistics."""

    z: np.ndarray
    residual: np.ndarray
    jacobian: np.ndarray
    model: dict[str, np.ndarray]
    iterations: int
    solve_time_s: float
    status: str
    active: list[str]
    radius_target: np.ndarray | None


def residual_expression(template, names, data: FitData, res: Residuals, quantities, z):
    """The weighted residuals [% of peak] of ``quantities`` (and of the radius when fitted)
    as an SX expression of the scaled values ``z``, with the model at every row."""
    point, _ = point_function(template, names)
    n = data.sx.size
    mapped = point.map(n)
    Fx, Fy, Mz = mapped(data.sx, data.sy, data.Fz, data.gamma, ca.repmat(z, 1, n))
    model = {"Fx": Fx, "Fy": Fy, "Mz": Mz}
    parts = []
    for q in quantities:
        pick = res.quantity == q
        if pick.any():
            rows = [int(i) for i in res.row[pick]]
            w = res.weight[pick] / res.scale[pick] * 100.0
            parts.append((model[q][rows].T - data.values[q][rows]) * w)
    radius, radius_target = radius_residuals(template, names, z, data)
    if radius is not None:
        parts.append(radius)
    return ca.vertcat(*parts), ca.vertcat(Fx, Fy, Mz), radius_target


def solve(
    template,
    names,
    data: FitData,
    res: Residuals,
    rule_loads,
    quantities,
    *,
    exact: bool = False,
    required: bool = True,
) -> Solution:
    """Minimize the weighted squared residuals of ``quantities`` over ``names`` with the
    rules as constraints (IPOPT, exact Jacobians; the Gauss-Newton Hessian J^T J of the
    residuals, or with ``exact`` the exact Hessian of the Lagrangian).

    With ``required=False`` a solve that stops at a feasible point without
    IPOPT's success (a kink of the model at the optimum) is returned with its
    status; else, and at an infeasible point, it raises.

    Raises
    ------
    SolverError
        IPOPT did not converge; the message holds its status.
    """
    z = ca.SX.sym("z", len(names))
    r, model, radius_target = residual_expression(template, names, data, res, quantities, z)
    g, labels = rule_expressions(template, names, z, rule_loads)
    g = ca.vertcat(*g)
    nlp = {"x": z, "f": 0.5 * ca.dot(r, r), "g": g}
    J = ca.jacobian(r, z)
    lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.numel())
    constraint_curvature, _ = ca.hessian(ca.dot(lam_g, g), z)
    gauss_newton = ca.Function(  # J^T J of the residuals and the exact curvature of the rules
        "gauss_newton",
        [z, ca.SX.sym("p", 0), lam_f, lam_g],
        [ca.triu(lam_f * ca.mtimes(J.T, J) + constraint_curvature)],
        ["x", "p", "lam_f", "lam_g"],
        ["hess_gamma_x_x"],
    )
    options = {**IPOPT_OPTIONS, "hess_lag": gauss_newton} if not exact else IPOPT_OPTIONS
    solver = ca.nlpsol("tmeasy_fit", "ipopt", nlp, options)
    started = time.perf_counter()
    sol = solver(
        x0=np.ones(len(names)),
        lbx=np.full(len(names), 1e-3),
        ubx=np.full(len(names), Z_MAX),
        lbg=np.full(g.numel(), MARGIN),
        ubg=np.full(g.numel(), np.inf),
    )
    elapsed = time.perf_counter() - started
    stats = solver.stats()
    zo = np.asarray(sol["x"]).ravel()
    values = ca.Function("fit_values", [z], [r, g, model])
    rv, gv, M = (np.asarray(v) for v in values(zo))
    if not stats["success"] and (required or not np.all(gv >= MARGIN * (1 - 1e-6))):
        raise SolverError(
            f"IPOPT: {stats['return_status']} after {stats['iter_count']} iterations"
        )
    active = [lab for lab, val in zip(labels, gv.ravel(), strict=True) if val < 10 * MARGIN]
    return Solution(
        z=zo,
        residual=rv.ravel(),
        jacobian=None,
        model={"Fx": M[0], "Fy": M[1], "Mz": M[2]},
        iterations=int(stats["iter_count"]),
        solve_time_s=elapsed,
        status=stats["return_status"],
        active=active,
        radius_target=radius_target,
    )


def jacobian_at(tire, names, data: FitData, res: Residuals, quantities):
    """(residuals, Jacobian) of ``quantities`` with respect to the scaled ``names`` at ``tire``."""
    z = ca.SX.sym("z", len(names))
    r, _, _ = residual_expression(tire, names, data, res, quantities, z)
    f = ca.Function("fit_jacobian", [z], [r, ca.jacobian(r, z)])
    rv, J = f(np.ones(len(names)))
    return np.asarray(rv).ravel(), np.asarray(J)

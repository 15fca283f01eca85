"""The least-squares problem of a fit and its IPOPT solution (docs/model/fit.md)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import SolverError
from ..model.moments import dynamic_radius, static_deflection
from ..params.parameters import TireParameters
from .data import QUANTITIES, FitData
from .kernels import row_kernel
from .model import (
    MARGIN,
    branch_labels,
    branch_rules,
    point_function,
    rule_expressions,
    scaled_values,
)

#: IPOPT's options of a fit.
IPOPT_OPTIONS = {
    "ipopt.print_level": 0,
    "ipopt.tol": 1e-8,
    # a stop short of tol counts where the objective has stopped changing: 10 iterations
    # with NLP error < 1e-3 and relative change < 1e-9 (the residuals' kinks, at sM, sS,
    # sy0, syE, leave a gradient that cannot be resolved much finer in the rows' units;
    # with 1e-10 the HMMWV file's chrono8 fit at --loads 1,2 went on at 97.3090688 +- 2e-8,
    # changing by 1e-10 to 2e-10 per iteration, to its first solve's limit, and its held
    # solves failed: exit 3)
    "ipopt.acceptable_tol": 1e-3,
    "ipopt.acceptable_iter": 10,
    "ipopt.acceptable_obj_change_tol": 1e-9,
    "ipopt.max_iter": 500,
    "ipopt.sb": "yes",
    "print_time": False,
    # CasADi's own recomputation of f, g and the multipliers after IPOPT differentiates
    # the objective, through the compiled row Functions (which have no derivatives);
    # a fit takes x from IPOPT and computes the rest itself
    "no_nlp_grad": True,
    "calc_f": False,
    "calc_g": False,
    "calc_lam_x": False,
    "calc_lam_p": False,
}


#: Smallest and largest ratio of a fitted value to its starting value.
Z_MIN, Z_MAX = 1e-3, 20.0
#: A scaled value within this factor of Z_MIN or Z_MAX is held at its bound.
AT_BOUND = 2.0
#: Violation of a rule [-] below which IPOPT's last iterate counts as feasible.
FEASIBLE_TOL = 1e-6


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
    """The optimum: scaled values ``z``, residual Jacobian, solver statistics; ``start``
    the values at z = 1 (the fit's box is Z_MIN to Z_MAX times them)."""

    z: np.ndarray
    residual: np.ndarray
    jacobian: np.ndarray
    model: dict[str, np.ndarray]
    iterations: int
    solve_time_s: float
    status: str
    active: list[str]
    radius_target: np.ndarray | None
    at_bounds: list[str]
    start: dict[str, float]


def row_functions(template, names, quantities, *, second: bool = False, jit=False):
    """The SX Functions of one row, compiled per ``jit`` (:mod:`.kernels`).

    Returns ``(values, gradients, seconds, p0)``: ``values(sx, sy, Fz, gamma, z,
    p0) -> (Fx; Fy; Mz)``, ``gradients(...)`` the gradient in ``z`` of each of
    ``quantities``, ``seconds`` with ``second`` {quantity: ``(..., c) -> c`` times its
    Hessian in ``z``} (else empty), and the template's vector ``p0``.
    """
    point, p0 = point_function(template, names)
    zs, P = ca.SX.sym("z", len(names)), ca.SX.sym("p0", p0.size)
    row = [ca.SX.sym(n) for n in ("sx", "sy", "Fz", "gamma")]
    values = point(*row, zs, P)
    grads = [ca.gradient(values[QUANTITIES.index(q)], zs) for q in quantities]
    value_fn = row_kernel(
        ca.Function("tmeasy_fit_rows", [*row, zs, P], [ca.vertcat(*values)]),
        jit,
        "the fit's tire at a row",
    )
    grad_fn = row_kernel(
        ca.Function("tmeasy_fit_grads", [*row, zs, P], grads),
        jit,
        f"the fit's gradients of {', '.join(quantities)} at a row",
    )
    seconds = {}
    c = ca.SX.sym("c")
    for q in quantities if second else ():
        hess = ca.hessian(values[QUANTITIES.index(q)], zs)[0]
        seconds[q] = row_kernel(
            ca.Function("tmeasy_fit_second", [*row, zs, P, c], [c * hess]),
            jit,
            f"the fit's Hessian of {q} at a row",
        )
    return value_fn, grad_fn, seconds, p0


def residual_function(
    template,
    names,
    data: FitData,
    res: Residuals,
    quantities,
    *,
    second: bool = False,
    jit=False,
):
    """``z -> (r, model)`` and ``z -> (r, J)``: the weighted residuals [% of peak] of
    ``quantities`` (and of the radius when fitted) at the scaled values ``z``, with the
    model (Fx; Fy; Mz) at every row or their Jacobian; and the Magic Formula's radius
    (None without it).  With ``second``, a third Function ``z -> sum_i r_i H_i`` (H_i
    the Hessian of residual i), the part of the exact Hessian of r.r/2 beyond J^T J.

    The tire is one SX Function of a row, ``z`` and the template's vector, with its
    gradients in ``z`` (:func:`row_functions`), mapped over the rows (MX): building it
    costs a few ms however many rows there are, where the rows' expressions written
    out in SX and differentiated took seconds.  ``jit``: compile the row Functions
    (:mod:`.kernels`; the same numbers, faster).
    """
    value_fn, grad_fn, seconds, p0 = row_functions(
        template, names, quantities, second=second, jit=jit
    )
    nz = len(names)
    zs = ca.SX.sym("z", nz)
    n = data.sx.size
    args = (data.sx, data.sy, data.Fz, data.gamma)
    shared = [False] * 4 + [True, True]  # z and p0: the same at every row
    value_rows = value_fn.map(n, shared, [False])
    grad_rows = grad_fn.map(n, shared, [False] * len(quantities))
    radius_sx, radius_target = radius_residuals(template, names, zs, data)
    radius = None
    if radius_sx is not None:
        radius = ca.Function("tmeasy_fit_radius", [zs], [radius_sx, ca.jacobian(radius_sx, zs)])
    z = ca.MX.sym("z", nz)
    model = value_rows(*args, z, p0)
    grad = dict(zip(quantities, grad_rows.call([*args, z, p0]), strict=True))
    r_parts, J_parts = [], []
    for q in quantities:
        pick = res.quantity == q
        if pick.any():
            rows = [int(i) for i in res.row[pick]]
            w = res.weight[pick] / res.scale[pick] * 100.0
            k = QUANTITIES.index(q)
            r_parts.append((model[k, rows].T - data.values[q][rows]) * w)
            J_parts.append((grad[q][:, rows] * np.tile(w, (nz, 1))).T)
    if radius is not None:
        rr, rJ = radius(z)
        r_parts.append(rr)
        J_parts.append(rJ)
    r, J = ca.vertcat(*r_parts), ca.vertcat(*J_parts)
    only = ca.Function("fit_residuals", [z], [r, model], ["z"], ["r", "model"])
    both = ca.Function("fit_residual_jacobian", [z], [r, J], ["z"], ["r", "J"])
    if not second:
        return only, both, radius_target
    total = ca.MX.zeros(nz, nz)
    offset = 0
    for q in quantities:
        pick = res.quantity == q
        if not pick.any():
            continue
        rows = res.row[pick]
        w = res.weight[pick] / res.scale[pick] * 100.0
        summed = seconds[q].map(n, [*shared, False], [True])
        select = ca.DM(
            ca.Sparsity.triplet(n, rows.size, list(map(int, rows)), list(range(rows.size))), 1.0
        )
        weights = ca.mtimes(select, r[offset : offset + rows.size] * w).T
        total += summed(*args, z, p0, weights)
        offset += rows.size
    if radius_sx is not None:
        weight_sym = ca.SX.sym("c", radius_sx.numel())
        radius_second = ca.Function(
            "tmeasy_fit_radius_second",
            [zs, weight_sym],
            [ca.hessian(ca.dot(weight_sym, radius_sx), zs)[0]],
        )
        total += radius_second(z, r[offset:])
    return only, both, radius_target, ca.Function("fit_second", [z], [total])


def solve(
    template,
    names,
    data: FitData,
    res: Residuals,
    rule_loads,
    quantities,
    *,
    required: bool = True,
    exact: bool = False,
    x0=None,
    branches=(),
    max_iter: int | None = None,
    jit=False,
) -> Solution:
    """Minimize the weighted squared residuals of ``quantities`` over ``names`` with the
    rules as constraints (IPOPT, exact Jacobians; the Hessian of the Lagrangian is the
    Gauss-Newton J^T J of the residuals plus the exact curvature of the rules), from the
    scaled start ``x0`` (default: the template, all ones).  ``branches`` holds the
    parabolic transition on one side of its switch, in every direction, at each listed
    load (:func:`.model.branch_rules`); ``max_iter`` replaces IPOPT_OPTIONS' limit;
    ``jit`` compiles the row Functions (:mod:`.kernels`).

    With ``required=False`` a solve that stops at a feasible point without
    IPOPT's success (a kink of the model at the optimum) is returned with its
    status; else, and at an infeasible point, it raises.

    One :class:`FitNlp` built and run once; :class:`FitNlp` runs one NLP for several
    sides of the same held loads.

    Raises
    ------
    SolverError
        IPOPT did not converge; the message holds its status.
    """
    loads = [Fz for Fz, _ in branches]
    nlp = FitNlp(template, names, data, res, rule_loads, quantities, exact=exact,
                 held_loads=loads, max_iter=max_iter, jit=jit)  # fmt: skip
    return nlp.run(x0=x0, sides=[side for _, side in branches], required=required)


class FitNlp:
    """The NLP of :func:`solve`, built once: the held transitions' sides (+1 or -1 per
    load of ``held_loads``) are its parameters, so the solves of a fit that hold the
    same loads on other sides (:func:`tmeasy_sym.fit.fit._held_transitions`) share its
    rows, rules, their curvature and IPOPT's set-up."""

    def __init__(
        self,
        template,
        names,
        data: FitData,
        res: Residuals,
        rule_loads,
        quantities,
        *,
        exact: bool = False,
        held_loads=(),
        max_iter: int | None = None,
        jit=False,
    ) -> None:
        nz = len(names)
        self.names, self.template = names, template
        residuals, jacobian, self.radius_target, *more = residual_function(
            template, names, data, res, quantities, second=exact, jit=jit
        )
        zs, sides = ca.SX.sym("z", nz), ca.SX.sym("sides", len(held_loads))
        gs, labels = rule_expressions(template, names, zs, rule_loads)
        held = branch_rules(template, names, zs, held_loads, sides)
        gs, self.rule_labels = ca.vertcat(*gs, *held), labels
        self.held_loads = list(held_loads)
        lam_g = ca.SX.sym("lam_g", gs.numel())
        self.rules = ca.Function("fit_rules", [zs, sides], [gs])
        curvature = ca.Function(
            "fit_rule_curvature",
            [zs, sides, lam_g],
            [ca.triu(ca.hessian(ca.dot(lam_g, gs), zs)[0])],
        )
        z, p = ca.MX.sym("z", nz), ca.MX.sym("p", len(held_loads))
        r, J = jacobian(z)
        lam_f, lam = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", gs.numel())
        gauss_newton = ca.Function(  # J^T J of the residuals and the exact curvature of the rules
            "gauss_newton",
            [z, p, lam_f, lam],
            [ca.triu(lam_f * (ca.mtimes(J.T, J) + (more[0](z) if exact else 0)))
             + curvature(z, p, lam)],
            ["x", "p", "lam_f", "lam_g"],
            ["hess_gamma_x_x"],
        )  # fmt: skip
        gradient = ca.Function(  # J^T r, from the rows' gradients rather than reverse AD
            "fit_gradient",
            [z, p],
            [0.5 * ca.dot(r, r), ca.mtimes(J.T, r)],
            ["x", "p"],
            ["f", "grad_f_x"],
        )
        r_only = residuals(z)[0]
        nlp = {"x": z, "p": p, "f": 0.5 * ca.dot(r_only, r_only), "g": self.rules(z, p)}
        options = {**IPOPT_OPTIONS, "hess_lag": gauss_newton, "grad_f": gradient}
        if max_iter is not None:
            options["ipopt.max_iter"] = max_iter
        if not exact:
            # the force stage: with the monotone barrier update IPOPT ends the mf_185 file in
            # a local optimum (objective 240.75) from every start tried, the adaptive one
            # reaches 239.16, and in fewer iterations on the other files
            # (docs/model/fit.md#problem)
            options["ipopt.mu_strategy"] = "adaptive"
        self.solver = ca.nlpsol("tmeasy_fit", "ipopt", nlp, options)
        self.residuals = residuals

    def run(self, *, x0=None, sides=(), required: bool = True) -> Solution:
        """One solve from ``x0`` with the held loads on ``sides`` (see :func:`solve`)."""
        nz, n_g = len(self.names), self.rules.size1_out(0)
        p = np.asarray(sides, dtype=float)
        started = time.perf_counter()
        sol = self.solver(
            x0=np.ones(nz) if x0 is None else x0,
            p=p,
            lbx=np.full(nz, Z_MIN),
            ubx=np.full(nz, Z_MAX),
            lbg=np.full(n_g, MARGIN),
            ubg=np.full(n_g, np.inf),
        )
        elapsed = time.perf_counter() - started
        stats = self.solver.stats()
        zo = np.asarray(sol["x"]).ravel()
        rv, M = (np.asarray(v) for v in self.residuals(zo))
        gv = np.asarray(self.rules(zo, p)).ravel()
        # IPOPT relaxes the bounds by its bound_relax_factor (1e-8): the rules hold to that
        feasible = bool(np.all(gv >= MARGIN - FEASIBLE_TOL))
        if not stats["success"] and (required or not feasible):
            raise SolverError(
                f"IPOPT: {stats['return_status']} after {stats['iter_count']} iterations",
                iterations=int(stats["iter_count"]),
                solve_time_s=elapsed,
            )
        labels = self.rule_labels + branch_labels(self.held_loads, sides)
        active = [lab for lab, val in zip(labels, gv, strict=True) if val < 10 * MARGIN]
        names = self.names
        return Solution(
            z=zo,
            residual=rv.ravel(),
            jacobian=None,
            model={"Fx": M[0], "Fy": M[1], "Mz": M[2]},
            iterations=int(stats["iter_count"]),
            solve_time_s=elapsed,
            status=stats["return_status"],
            active=active,
            radius_target=self.radius_target,
            at_bounds=[
                n
                for n, v in zip(names, zo, strict=True)
                if not Z_MIN * AT_BOUND < v < Z_MAX / AT_BOUND
            ],
            start={n: float(getattr(self.template, n)) for n in names},
        )


def active_rules_at(tire, names, rule_loads, branches=()) -> tuple[list[str], np.ndarray]:
    """The rules (and the held ``branches``) that bind at ``tire`` (g < 10*MARGIN) and
    their gradients in the scaled ``names`` (rows)."""
    zs = ca.SX.sym("z", len(names))
    g, labels = rule_expressions(tire, names, zs, rule_loads)
    loads, sides = [Fz for Fz, _ in branches], [side for _, side in branches]
    held = branch_rules(tire, names, zs, loads, sides)
    g, labels = ca.vertcat(*g, *held), labels + branch_labels(loads, sides)
    gv, A = (
        np.asarray(v)
        for v in ca.Function("fit_rules_at", [zs], [g, ca.jacobian(g, zs)])(np.ones(len(names)))
    )
    pick = np.flatnonzero(gv.ravel() < 10 * MARGIN)
    return [labels[i] for i in pick], A[pick]


def jacobian_at(tire, names, data: FitData, res: Residuals, quantities):
    """(residuals, Jacobian) of ``quantities`` with respect to the scaled ``names`` at ``tire``."""
    _, f, _ = residual_function(tire, names, data, res, quantities)
    rv, J = f(np.ones(len(names)))
    return np.asarray(rv).ravel(), np.asarray(J)

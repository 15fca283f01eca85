"""``fit_tire``: TMeasy parameters fitted to a Magic Formula file or to measured points.

docs/model/fit.md.  The fitted fields are the five characteristic values of
both directions at FzN and at 2*FzN, the trail data (nL0, sy0, syE and their
twins) where the data have Mz, and the radius weights (rD_weight,
rD_weight_2) where the file has the effective rolling radius (BREFF, DREFF,
FREFF).  FzN is half the largest load of the fit, so that the data reach
2*FzN.  The other fields come from the file where it gives them (r0, width,
cz1 = cz2, dz, fR) and else from the ``base`` tire, listed in ``assumed``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import threading
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from ..codegen.compiler import check_jit, compiles
from ..errors import ParameterError, SolverError
from ..files import read_text_file
from ..notes import note
from ..params.io_tir import TirFile, parse_tir
from ..params.layout import TireStructure
from ..params.parameters import TireParameters, check_convention
from ..params.tires import load_tire
from .data import FitData, csv_data, tir_data
from .guess import axis_guess, trail_guess
from .model import CHARACTERISTIC, RULE_LOADS, fitted_names, transition_margins, with_values
from .output import table_lines
from .solve import (
    Z_MAX,
    Z_MIN,
    FitNlp,
    active_rules_at,
    jacobian_at,
    residual_layout,
    row_functions,
    solve,
)
from .stats import identification

#: Fields a fit takes from the base tire when the source does not give them.
FROM_BASE = ("cx", "cy", "dx", "dy", "vN")
#: Relative singular value below which a direction of the scaled Jacobian is not identified.
IDENTIFIABLE = 1e-6
#: IPOPT's statuses of a converged solve.
SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
#: |correlation| above which a pair of parameters is reported.
CORRELATED = 0.95
#: With the parabolic transition (chrono8): a load whose transition is within this relative
#: margin of its switch to the cubic where the force stage stopped, or astride it, is also
#: held on the other side, at most FLIPS loads
#: (:func:`~tmeasy_sym.model.characteristic.transition_margin`).
NEAR_SWITCH, FLIPS = 1e-2, 3
#: Iteration limit of the force stage's first solve with the parabolic transition, before
#: its transitions are held (IPOPT_OPTIONS' limit without it).
PARABOLIC_MAX_ITER = 100
#: Iteration limit of each solve with the transitions held (HMMWV: 93 to 124 where they
#: converge).
HELD_MAX_ITER = 250


@dataclass(frozen=True, slots=True)
class FitResult:
    """The outcome of :func:`fit_tire`.

    Attributes
    ----------
    tire : TireParameters
        The fitted tire (validated: every rule holds).
    parameters : dict
        Fitted field -> {"value", "stderr"} (stderr None where not identified).
    rms_percent_of_peak, max_percent_of_peak : dict
        Quantity -> kind ("pure", "combined") -> load [N] (as text) -> % of the
        quantity's pure-slip peak at that load.
    correlated_pairs : list
        ``[a, b, r]`` with |r| > :data:`CORRELATED`.
    unidentifiable : list of str
        The fields the data cannot determine (small singular values).
    active_rules : list of str
        The rules that hold with equality at the optimum (the constraints that bind).
    at_bounds : list of str
        The fields at a bound of the fit (within a factor 2 of 1e-3 or 20 times their
        starting value; the data alone would take them further).  Their standard
        error is the spread of an estimate cut off at the bound.
    notes : list of str
        Exclusions and extrapolations of the data.
    conditional_stderr : dict
        Field -> its smaller standard error with the values of ``at_bounds`` held at
        their bounds (as equalities), where its ``stderr`` (the spread with the bounds
        as inequalities) is more than 1.5 times larger (docs/model/fit.md#standard-errors).
    iterations : int
    solve_time_s : float
        IPOPT's iterations and its wall time [s].
    data : FitData
    model : dict
        Quantity -> the fitted model at every row of ``data``.
    """

    tire: TireParameters
    parameters: dict
    rms_percent_of_peak: dict
    max_percent_of_peak: dict
    correlated_pairs: list
    unidentifiable: list
    active_rules: list
    notes: list
    iterations: int
    solve_time_s: float
    data: FitData = field(repr=False)
    model: dict = field(repr=False)
    radius: dict = field(default_factory=dict)
    solver_status: dict = field(default_factory=dict)
    at_bounds: list = field(default_factory=list)
    conditional_stderr: dict = field(default_factory=dict)

    def table_lines(self) -> list[str]:
        """The text table of ``tmeasy fit``."""

        return table_lines(self)

    def summary(self) -> dict:
        """The JSON-able summary (``tmeasy fit --json``)."""
        return {
            "source": self.tire.source,
            "rms_percent_of_peak": self.rms_percent_of_peak,
            "max_percent_of_peak": self.max_percent_of_peak,
            "parameters": self.parameters,
            "correlated_pairs": self.correlated_pairs,
            "unidentifiable": self.unidentifiable,
            "active_rules": self.active_rules,
            "at_bounds": self.at_bounds,
            "conditional_stderr": self.conditional_stderr,
            "radius": self.radius,
            "notes": self.notes,
            "iterations": self.iterations,
            "solver_status": self.solver_status,
            "solve_time_s": self.solve_time_s,
        }


def _base_tire(base) -> TireParameters:
    return base if isinstance(base, TireParameters) else load_tire(base)


def template_tire(data: FitData, base: TireParameters, convention: str) -> TireParameters:
    """The starting tire: guessed characteristic and trail, the geometry of the source."""
    loads = data.loads
    FzN = max(loads) / 2.0
    v = data.vertical
    values: dict = {"FzN": FzN, "Fz_min": min(loads), "Fz_max": max(loads)}
    for axis in "xy":
        for suffix, Fz in (("", FzN), ("_2", 2 * FzN)):
            names = TireParameters.characteristic_names(axis, suffix)
            values.update(zip(names, axis_guess(data, axis, Fz), strict=True))
    assumed = [n for n in FROM_BASE]
    geometry = {"r0": v.get("r0", base.r0), "width": v.get("width", base.width)}
    if "cz" in v:
        geometry.update(cz1=v["cz"], cz2=v["cz"], dz=v.get("dz", base.dz))
    else:
        geometry.update(cz1=base.cz1, cz2=base.cz2, dz=base.dz)
        assumed += [n for n in ("cz1", "cz2") if getattr(base, n) is not None]
    if "r0" not in v:
        assumed += ["r0", "width"]
    values.update(geometry)
    if v.get("QSY1", 0.0) > 0:
        values.update(fR=v["QSY1"], fR_2=v["QSY1"])
    with_mz = "Mz" in data.quantities()
    if with_mz and values["cz1"] is None:
        raise ParameterError(
            "Mz",
            "given",
            "the trail needs the vertical stiffness: the base tire"
            " has no cz1, cz2 (choose one that has, e.g. hmmwv)",
        )
    if with_mz:
        for suffix, Fz in (("", FzN), ("_2", 2 * FzN)):
            L = 2.0 * math.sqrt(values["r0"] * Fz / values["cz1"])
            sy_max = float(np.max(np.abs(data.sy)))
            names = [n + suffix for n in ("nL0", "sy0", "syE")]
            values.update(zip(names, trail_guess(data, Fz, L, sy_max), strict=True))
    else:
        values.update(dict.fromkeys(("nL0", "sy0", "syE", "nL0_2", "sy0_2", "syE_2")))
    radius = {"BREFF", "DREFF", "FREFF", "cz"} <= set(v)
    values.update(rD_weight=0.5, rD_weight_2=0.5 if radius else None)
    try:
        tire = _replace(base, data, convention, values)
    except ParameterError:  # the guessed twins break a rule between the loads: start linear
        for axis in "xy":
            for i, name in enumerate(TireParameters.characteristic_names(axis)):
                values[name + "_2"] = values[name] * (1.0 if i in (2, 4) else 2.0)
        if values["nL0"] is not None:
            values.update({n + "_2": values[n] for n in ("nL0", "sy0", "syE")})
        tire = _replace(base, data, convention, values)
    return dataclasses.replace(
        tire, assumed=tuple(n for n in assumed if getattr(tire, n) is not None)
    )


def _replace(base, data, convention, values) -> TireParameters:
    return dataclasses.replace(
        base,
        name=Path(data.source.split()[3] if data.source.startswith("Magic") else "fit").stem,
        source=data.source,
        convention=convention,
        repair="none",
        mu0=1.0,
        mu=None,
        Fz_cap=None,
        assumed=(),
        c_psi=None,
        d_psi=None,
        patch_width=None,
        patch_length=None,
        **values,
    )


def _errors(data: FitData, model: dict, res) -> tuple[dict, dict]:
    rms: dict = {}
    worst: dict = {}
    for q in np.unique(res.quantity):
        for kind in ("pure", "combined"):
            for Fz in data.loads:
                pick = (res.quantity == q) & (res.kind == kind) & (res.load == Fz)
                if not pick.any():
                    continue
                rows = res.row[pick]
                e = (model[q][rows] - data.values[q][rows]) / res.scale[pick] * 100.0
                key = f"{Fz:.6g}"
                rms.setdefault(q, {}).setdefault(kind, {})[key] = float(np.sqrt(np.mean(e * e)))
                worst.setdefault(q, {}).setdefault(kind, {})[key] = float(np.max(np.abs(e)))
    return rms, worst


def fit_tire(
    source,
    *,
    loads=None,
    camber_deg: float = 0.0,
    convention: str = "paper",
    base="paper",
    jit="auto",
) -> FitResult:
    """Fit the TMeasy parameters to a Magic Formula file or to measured points.

    Parameters
    ----------
    source : path, TirFile or FitData
        A ``.tir`` file (read with :func:`~tmeasy_sym.params.io_tir.read_tir`),
        a ``.csv`` file (:func:`~tmeasy_sym.fit.csv_data`) or rows.
    loads : sequence of float, optional
        For a .tir file: load factors times FNOMIN*LFZO (default 0.5, 1, 1.5, 2).
    camber_deg : float
        Camber of the .tir file's rows [deg].
    convention : {"paper", "chrono8"}
        The force equations of the fitted tire.
    base : str or TireParameters
        The tire whose values the data cannot give (cx, cy, dx, dy, vN; and for
        measured points r0, width, cz1, cz2) are taken from.
    jit : bool or "auto"
        Compile the tire's row Functions to C (:mod:`tmeasy_sym.fit.kernels`): True,
        False, or "auto" (default: where a C compiler is found).  The same numbers,
        2 to 6 times faster once the kernels are compiled (docs/model/fit.md#speed).

    Returns
    -------
    FitResult

    Raises
    ------
    ParameterError
        Bad input (the message names the key); ``SolverError`` if IPOPT fails.
    """
    check_convention(convention)
    check_jit(jit)
    base = _base_tire(base)
    data = _data(source, loads, camber_deg)
    template = template_tire(data, base, convention)
    names = fitted_names(template.nL0 is not None, template.rD_weight_2 is not None)
    rest = [n for n in names if n not in CHARACTERISTIC]  # the trail stage's
    trail_quantities = ["Mz"] if "Mz" in data.quantities() else []
    ahead = _compile_ahead(template, rest, trail_quantities, jit)
    try:
        return _fit(data, template, names, rest, trail_quantities, jit)
    finally:
        if ahead is not None:
            ahead.join()


def _compile_ahead(template, names, quantities, jit):
    """The trail stage's row kernels (:func:`.solve.row_functions`) compiled in a thread
    of their own while the force stage runs, or None (nothing to compile).  A compile
    is a process of its own, so it runs on another core; the trail stage then finds the
    kernels loaded (its own call waits for one still being built).  An error here is
    left to that call, which meets it again."""
    if not (names and quantities and compiles(jit)):
        return None

    def build():
        with contextlib.suppress(Exception):
            row_functions(template, names, quantities, second=True, jit=jit)

    thread = threading.Thread(target=build, name="tmeasy-fit-kernels", daemon=True)
    thread.start()
    return thread


def _fit(data, template, names, rest, trail_quantities, jit) -> FitResult:
    """:func:`fit_tire` after its checks: the force stage, the trail stage, the errors."""
    res = residual_layout(data)
    lo, hi = template.load_range
    # Python floats: SX arithmetic with numpy scalars goes through numpy's conversions,
    # which made the rules' expressions several times slower to write out
    rule_loads = [float(Fz) for Fz in np.linspace(lo, hi, RULE_LOADS)]
    forces = [q for q in ("Fx", "Fy") if q in data.quantities()]
    chars = [n for n in names if n in CHARACTERISTIC]
    parabolic = TireStructure.of(template).transition == "parabolic"
    first = solve(
        template, chars, data, res, rule_loads, forces, required=False,
        max_iter=PARABOLIC_MAX_ITER if parabolic else None, jit=jit,
    )  # fmt: skip
    tire = _scaled(template, chars, first.z)
    iterations, solve_time = first.iterations, first.solve_time_s
    status = {"forces": first.status}
    branches = ()
    if first.status not in SUCCESS and parabolic:
        # the force jumps where the transition switches to its cubic fallback: from where
        # IPOPT stopped, held on one side of the switch at each of the data's loads
        first, branches, spent, time_spent = _held_transitions(
            tire, chars, data, res, rule_loads, forces, jit
        )
        tire = _scaled(tire, chars, first.z)
        iterations, solve_time = iterations + spent, solve_time + time_spent
        status["forces"] += f", restarted with the transitions held: {first.status}"
    elif first.status not in SUCCESS:  # once more, from the feasible point where IPOPT stopped
        first = solve(tire, chars, data, res, rule_loads, forces, jit=jit)
        tire = _scaled(tire, chars, first.z)
        iterations, solve_time = iterations + first.iterations, solve_time + first.solve_time_s
        status["forces"] += f", restarted: {first.status}"
    active, sol = first.active, first
    if rest:  # the trail and the radius, the forces held
        sol = solve(
            tire,
            rest,
            data,
            res,
            rule_loads,
            trail_quantities,
            exact=True,
            required=False,
            jit=jit,
        )
        tire = _scaled(tire, rest, sol.z)
        iterations, solve_time = iterations + sol.iterations, solve_time + sol.solve_time_s
        active = active + sol.active
        status["trail_radius"] = sol.status
        if sol.status not in SUCCESS:
            data.notes.append(
                f"the trail and radius fit stopped with IPOPT's {sol.status}: its values are"
                " those of the last (feasible) iterate, not a converged optimum"
            )
    model = {q: first.model[q] if q in forces else sol.model[q] for q in ("Fx", "Fy", "Mz")}
    rms, worst = _errors(data, model, res)
    p0 = np.array([getattr(tire, n) for n in names])
    r, J = jacobian_at(tire, names, data, res, data.quantities())
    at_bounds = first.at_bounds + (sol.at_bounds if sol is not first else [])
    if at_bounds:
        data.notes.append(
            f"{', '.join(at_bounds)} at a bound of the fit (1e-3 or 20 times the starting"
            " value; the data alone would take them further): the standard error is the spread"
            " of an estimate cut off at the bound (docs/model/fit.md#standard-errors)"
        )
    _, A = active_rules_at(tire, names, rule_loads, branches)
    start = {**first.start, **sol.start}
    z = p0 / np.array([start[n] for n in names])  # the ratio the fit's box bounds
    ident = identification(
        names, r, J, p0, IDENTIFIABLE, CORRELATED, A,
        at_bounds=at_bounds, lower=Z_MIN / z - 1, upper=Z_MAX / z - 1,
    )  # fmt: skip
    if ident.conditional:  # errors over 1.5 times larger than with the bounds equalities
        held = ", ".join(at_bounds)
        errors = ", ".join(
            f"{n} {ident.stderr[n]:.3g} ({e:.3g})" for n, e in ident.conditional.items()
        )
        data.notes.append(
            f"standard errors with {held} free to leave the bound (held at it): {errors}"
        )
    radius = {}
    if sol.radius_target is not None:
        radius = {"Re_file_m": sol.radius_target.tolist()}
    return FitResult(
        tire=tire,
        parameters={
            n: {"value": float(getattr(tire, n)), "stderr": ident.stderr[n]} for n in names
        },
        rms_percent_of_peak=rms,
        max_percent_of_peak=worst,
        correlated_pairs=ident.correlated,
        unidentifiable=ident.unidentifiable,
        active_rules=active,
        at_bounds=at_bounds,
        notes=list(data.notes),
        iterations=iterations,
        solve_time_s=solve_time,
        data=data,
        model=model,
        radius=radius,
        solver_status=status,
        conditional_stderr=ident.conditional,
    )


def _held_transitions(tire, chars, data, res, rule_loads, forces, jit):
    """The force stage again from ``tire`` (where IPOPT stopped) with the parabolic
    transition held on one side of its switch in every direction at each load of the data
    (:func:`.model.branch_rules`): on its side there, the parabolas' where its side
    changes with the direction; and once more for each load whose side changes, or
    whose transition lies within NEAR_SWITCH of the switch, with that load held on the
    other side (at most FLIPS, the nearest first).  The converged solve of the smallest
    objective is kept.

    Returns (solution, branches, iterations, solve time) of these solves; raises
    SolverError where none converges.
    """
    z = ca.SX.sym("z", len(chars))
    loads = [float(Fz) for Fz in data.loads]
    columns = [ca.vertcat(*transition_margins(tire, chars, z, Fz)) for Fz in loads]
    margins = ca.Function("transition_margins", [z], [ca.horzcat(*columns)])
    margin = np.asarray(margins(np.ones(len(chars))))  # directions x loads
    mixed = (margin > 0).any(axis=0) & (margin <= 0).any(axis=0)
    sides = np.where(mixed | (margin > 0).all(axis=0), 1, -1)
    nearest = np.where(mixed, 0.0, np.abs(margin).min(axis=0))
    flips = [i for i in np.argsort(nearest, kind="stable")[:FLIPS] if nearest[i] < NEAR_SWITCH]
    candidates = [sides] + [np.where(np.arange(sides.size) == i, -sides, sides) for i in flips]
    best, last, iterations, solve_time = None, None, 0, 0.0
    nlp = FitNlp(
        tire,
        chars,
        data,
        res,
        rule_loads,
        forces,
        held_loads=loads,
        max_iter=HELD_MAX_ITER,
        jit=jit,
    )  # fmt: skip  (one NLP, the sides its p)
    for held in candidates:
        branches = tuple((Fz, int(side)) for Fz, side in zip(loads, held, strict=True))
        try:
            sol = nlp.run(sides=[side for _, side in branches])
        except SolverError as error:
            iterations, solve_time = iterations + error.iterations, solve_time + error.solve_time_s
            last = error
            continue
        iterations, solve_time = iterations + sol.iterations, solve_time + sol.solve_time_s
        objective = float(sol.residual @ sol.residual)
        if best is None or objective < best[0]:
            best = (objective, sol, branches)
    if best is None:
        raise SolverError(f"{last} (the force stage, its transitions held on either side)")
    return best[1], best[2], iterations, solve_time


def _scaled(tire: TireParameters, names, z) -> TireParameters:
    return with_values(tire, names, np.asarray(z) * np.array([getattr(tire, n) for n in names]))


def _data(source, loads, camber_deg) -> FitData:
    if isinstance(source, FitData):
        return source
    if isinstance(source, TirFile):
        return tir_data(source, loads=loads, camber_deg=camber_deg)
    suffix = Path(source).suffix.lower()
    if suffix == ".tir":  # read_tir's note on the unused keys once the options are checked
        tir = parse_tir(read_text_file(source, "tire property file"), name=Path(source).name)
        data = tir_data(tir, loads=loads, camber_deg=camber_deg)
        if tir.unused:
            note(f"{tir.name}: {len(tir.unused)} keys the Magic Formula model does not use")
        return data
    if suffix == ".csv":
        if loads is not None:
            raise ParameterError("--loads", loads, "a CSV fit takes the CSV's own loads")
        return csv_data(source)
    raise ParameterError("source", str(source), "must be a .tir or a .csv file")

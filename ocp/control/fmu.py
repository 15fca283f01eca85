"""The NMPC as a co-simulation FMU: ``tmeasy fmu --model nmpc-abs``.

The FMU's ``fmi2DoStep`` runs, per sample, the generated C of the per-sample
Function of :mod:`ocp.control.step` (the EKF, the shift and one real-time
iteration), the same Function that :mod:`ocp.control.kernel` compiles for
:func:`ocp.control.run_abs`: a tmeasy_sym sampled-system FMU
(:mod:`tmeasy_sym.fmu.sampled`) whose discrete state is the controller's
between samples.

- inputs: the measured state ``x`` [m], ``v`` [m/s], ``Omega`` [rad/s],
  ``xe`` [m] (what the loop's ``measure`` gives the controller) and the
  brake's largest torque ``TBmax`` [N m];
- outputs: ``TB_command`` [N m] (the brake capacity to hold over the next
  sample), ``mu_estimate``, the filtered state ``x_est``, ``v_est``,
  ``Omega_est``, ``xe_est``, the slip of the filtered state ``sxN_est``
  and the slip predicted one sample ahead with the command held
  ``sxN_pred``, the QP's ``slack`` and ``gap``, ``accepted`` (1 when the
  step was taken, 0 when it was refused) and ``refused`` (refused steps
  since the start);
- tunable parameters: ``alpha`` [rad], the scales ``v_ref`` [m/s] and
  ``x_ref`` [m], ``noise`` (the filter's measurement noise, a fraction of
  the scales), ``mu_guess`` (the filter's prior of mu) and every tire and
  car value of the step's parameter vector (:func:`kernel_layout`);
- the discrete state (the last command, the estimate and its covariance,
  the previous solution): in the instance, started at the first sample
  from the measured state and ``mu_guess`` as :class:`~ocp.control.loop.Controller`
  starts, afresh after ``fmi2Reset``.

The sample time, the horizon and the nodes are fixed at build: a
communication step must be a whole number of samples (else ``fmi2Error``
with the message "the communication step ... is not a multiple of the
sample time ...").  A doStep from t to t + Ts computes the command from the
inputs set before it; the loop of :func:`~ocp.control.run_abs` applies it
over [t, t + Ts] (the controller's work taken as instantaneous); a HIL loop
that applies it at t + Ts adds one sample of delay.
"""

from __future__ import annotations

import argparse
import math
import os
from dataclasses import fields
from pathlib import Path

import casadi as ca

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.fmu.models import Variable
from tmeasy_sym.fmu.plugins import FmuPlugin
from tmeasy_sym.fmu.sampled import SampledModel, build_sampled_fmu
from tmeasy_sym.params.layout import car_layout, tire_layout
from tmeasy_sym.params.overrides import apply_overrides, parse_sets
from tmeasy_sym.params.parameters import QuarterCarParameters, TireParameters
from tmeasy_sym.params.sets import paper_quarter_car
from tmeasy_sym.params.tires import load_tire

from ..problems.braking.problem import BrakingProblem
from .formulation import Z_SIZE, Model, kernel_layout
from .loop import scenario_values
from .options import EstimatorOptions, NmpcOptions
from .step import step_function

#: The FMU's inputs: (name, unit, description).
INPUTS = (
    ("x", "m", "measured travelled distance"),
    ("v", "m/s", "measured car speed"),
    ("Omega", "rad/s", "measured wheel angular velocity"),
    ("xe", "m", "measured longitudinal tire deflection"),
    ("TBmax", "N m", "largest brake torque, > 0 (the command is u*TBmax, 0 < u <= 1)"),
)
#: The FMU's outputs: (name, unit, description).
OUTPUTS = (
    ("TB_command", "N m", "brake torque capacity to hold over the next sample"),
    ("mu_estimate", "", "estimated road friction"),
    ("x_est", "m", "filtered travelled distance"),
    ("v_est", "m/s", "filtered car speed"),
    ("Omega_est", "rad/s", "filtered wheel angular velocity"),
    ("xe_est", "m", "filtered tire deflection"),
    ("sxN_est", "", "normalized longitudinal slip of the filtered state"),
    ("sxN_pred", "", "normalized slip predicted one sample ahead, the command held"),
    ("slack", "", "slack of the soft slip and v >= 0 bounds"),
    ("accepted", "", "1: the QP step was taken; 0: refused (not finite)"),
    ("gap", "", "the QP's final mean complementarity"),
    ("refused", "", "refused QP steps since the start"),
)
#: The scenario parameters (the step's, TBmax aside, which is an input), and units.
SCENARIO_PARAMETERS = (
    ("alpha", "rad", "road slope, positive uphill"),
    ("v_ref", "m/s", "speed scale (the initial speed)"),
    ("x_ref", "m", "distance scale (the point-mass stopping distance)"),
    ("noise", "", "measurement noise of the filter, a fraction of the scales"),
)
#: The bounds the FMU keeps on its inputs and parameters, as the fields ``above`` and
#: ``strict`` of their :class:`~tmeasy_sym.fmu.models.Variable`: a value at or below a
#: strict bound (below a non-strict one) is refused with fmi2Error, and so is any value
#: that is not finite (tmeasy_sym.fmu.sampled).
BOUNDS = {
    "TBmax": {"above": 0.0},
    "v_ref": {"above": 0.0},
    "x_ref": {"above": 0.0},
    "noise": {"above": 0.0, "strict": False},
    "mu_guess": {"above": 0.0},
}
#: The options of ``tmeasy fmu`` this model adds (their dest; default None each).
OPTIONS = ("nodes", "sample_ms", "horizon_s", "v0", "tbmax", "slope_deg")
_FLAGS = {
    "nodes": "--nodes",
    "sample_s": "--sample-ms",
    "horizon_s": "--horizon-s",
    "v0": "--v0",
    "TBmax": "--tbmax",
    "slope_deg": "--slope-deg",
}


def _units(cls) -> dict[str, str]:
    units = {f.name: f.metadata.get("unit") or "" for f in fields(cls)}
    return {k: "" if u == "-" else u for k, u in units.items()}


def abs_fmu_model(
    problem: BrakingProblem,
    tire: TireParameters,
    car: QuarterCarParameters,
    options: NmpcOptions | None = None,
    estimator: EstimatorOptions | None = None,
    noise: float = 0.0,
) -> SampledModel:
    """The NMPC's sampled model (module docstring), its start values from ``problem``
    (TBmax, the slope, the scales of v0), ``tire``, ``car`` and ``noise``.

    Raises
    ------
    ParameterError
        As :class:`~ocp.control.loop.Controller` (a case the car cannot stop in).
    """
    options = options or NmpcOptions()
    estimator = estimator or EstimatorOptions()
    if not (math.isfinite(noise) and 0 <= noise <= 0.2):
        raise ParameterError("noise", noise, "must be in [0, 0.2]")
    layout = kernel_layout(tire)
    N = options.nodes
    F = step_function(tire, options, estimator)
    scenario = scenario_values(problem, tire, car, noise)
    start = layout.pack(scenario=scenario, tire=tire, car=car)
    mu0 = estimator.mu_guess if estimator.mu_guess is not None else float(tire.mu)
    n_par = layout.size
    # p = (alpha, v_ref, x_ref, noise, p_tire, p_car, mu_guess); par = (TBmax, p[:n_par - 1])
    p_start = [*start[1:], mu0]
    names = [*layout.names[1:], "mu_guess"]
    units = _units(TireParameters) | _units(QuarterCarParameters)
    scenario_text = {n: (u, d) for n, u, d in SCENARIO_PARAMETERS}
    parameters = []
    for name, value in zip(names, p_start, strict=True):
        if name in scenario_text:
            unit, text = scenario_text[name]
        elif name == "mu_guess":
            unit, text = "", "prior of the road friction of the filter"
        else:
            group = "tire" if name in tire_layout(tire).names else "car"
            unit, text = units.get(name, ""), f"{group} {name} (the controller's model)"
        parameters.append(Variable(name=name, unit=unit, start=float(value), description=text,
                                   **BOUNDS.get(name, {})))  # fmt: skip
    assert layout.names[0] == "TBmax" and car_layout().size + tire_layout(tire).size + 5 == n_par

    u, p = ca.SX.sym("u", len(INPUTS)), ca.SX.sym("p", n_par)
    par = ca.vertcat(u[4], p[: n_par - 1])
    model = Model(tire, par)
    floor = ca.fmax(model.scenario["noise"], estimator.measurement_floor)
    P0 = ca.diag(ca.vertcat((floor * model.scales()) ** 2, estimator.mu_sigma0**2))
    s0 = ca.vertcat(
        0.0,
        u[:4],
        p[n_par - 1],
        ca.DM.zeros(Z_SIZE - 5),
        ca.densify(ca.reshape(P0, 25, 1)),
        ca.DM.zeros(N),
        0.0,
    )
    init = ca.Function("nmpc_fmu_init", [u, p], [s0], ["u", "p"], ["s"], {"cse": True})

    # the slips of the filtered state and one sample ahead (SX, called below on MX)
    z, cap = ca.SX.sym("z", 5), ca.SX.sym("capacity")
    ahead = model.rk4(z[:4], cap, z[4], options.sample_s, options.substeps)
    slips = ca.Function(
        "nmpc_fmu_slips",
        [z, cap, u, p],
        [model.rhs(z[:4], cap, z[4])[1], model.rhs(ahead, cap, z[4])[1]],
        {"cse": True},
    )

    nz = Z_SIZE
    s = ca.MX.sym("s", 1 + nz + 25 + N + 1)
    um, pm = ca.MX.sym("u", len(INPUTS)), ca.MX.sym("p", n_par)
    cap_prev, z_prev, P_prev = s[0], s[1 : 1 + nz], s[1 + nz : 26 + nz]
    u_prev, refused = s[26 + nz : 26 + nz + N], s[26 + nz + N]
    parm = ca.vertcat(um[4], pm[: n_par - 1])
    cap, z_new, P_new, u_new, slack, ok, gap = F(um[:4], cap_prev, z_prev, P_prev, u_prev, parm)
    refused = refused + (1 - ok)
    sx_est, sx_pred = slips(z_new[:5], cap, um, pm)
    s_next = ca.vertcat(cap, z_new, P_new, u_new, refused)
    y = ca.vertcat(cap, z_new[4], z_new[:4], sx_est, sx_pred, slack, ok, gap, refused)
    step = ca.Function("nmpc_fmu_step", [s, um, pm], [s_next, y], ["s", "u", "p"], ["s_next", "y"])

    input_start = {"TBmax": problem.TBmax}
    output_start = {"mu_estimate": mu0, "accepted": 1.0}
    return SampledModel(
        identifier="tmeasy_nmpc_abs",
        description=(
            f"NMPC braking controller (EKF on mu and one real-time iteration per sample),"
            f" Ts = {options.sample_s:g} s, H = {options.horizon_s:g} s, N = {N},"
            f" model tire {tire.name}"
        ),
        inputs=tuple(
            Variable(
                name=n,
                unit=un,
                start=input_start.get(n, 0.0),
                description=d,
                **BOUNDS.get(n, {}),
            )
            for n, un, d in INPUTS
        ),
        outputs=tuple(
            Variable(name=n, unit=un, start=output_start.get(n, 0.0), description=d)
            for n, un, d in OUTPUTS
        ),
        parameters=tuple(parameters),
        sample_s=options.sample_s,
        init=init,
        step=step,
    )


def build_abs_fmu(
    path: str | os.PathLike,
    problem: BrakingProblem,
    tire: TireParameters,
    car: QuarterCarParameters,
    options: NmpcOptions | None = None,
    estimator: EstimatorOptions | None = None,
    noise: float = 0.0,
    **build,
) -> Path:
    """Build the NMPC's FMU into ``path`` (``.fmu``); ``build`` goes to
    :func:`tmeasy_sym.fmu.sampled.build_sampled_fmu` (``flags``)."""
    model = abs_fmu_model(problem, tire, car, options, estimator, noise)
    return build_sampled_fmu(path, model, **build)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``--model nmpc-abs`` on the ``fmu`` parser (default None each)."""
    group = parser.add_argument_group("--model nmpc-abs (the NMPC braking controller)")
    group.add_argument(
        "--nodes", type=int, default=None, help="control intervals of the horizon (default 10)"
    )
    group.add_argument(
        "--sample-ms", type=float, default=None, help="sample time [ms], fixed (default 2)"
    )
    group.add_argument(
        "--horizon-s", type=float, default=None, help="prediction horizon [s] (default 0.05)"
    )
    group.add_argument(
        "--v0",
        type=float,
        default=None,
        help="initial speed [m/s] of the scales v_ref, x_ref (default 20)",
    )
    group.add_argument(
        "--tbmax", type=float, default=None, help="start of the TBmax input [N m] (default 2000)"
    )
    group.add_argument(
        "--slope-deg",
        type=float,
        default=None,
        help="start of the alpha parameter [deg], positive uphill (default 0)",
    )


def _given(args, name: str, default: float) -> float:
    value = getattr(args, name)
    return default if value is None else value


def case_of(args) -> tuple[BrakingProblem, TireParameters, QuarterCarParameters, NmpcOptions]:
    """Problem, tire, car and controller options from the arguments (flags in the errors)."""
    defaults = NmpcOptions()
    nodes = _given(args, "nodes", defaults.nodes)
    sample_ms = _given(args, "sample_ms", 1e3 * defaults.sample_s)
    horizon_s = _given(args, "horizon_s", defaults.horizon_s)
    v0, tbmax = _given(args, "v0", 20.0), _given(args, "tbmax", 2000.0)
    slope_deg = _given(args, "slope_deg", 0.0)
    for flag, value in (("--sample-ms", sample_ms), ("--horizon-s", horizon_s), ("--v0", v0),
                        ("--tbmax", tbmax), ("--slope-deg", slope_deg)):  # fmt: skip
        if not math.isfinite(value):
            raise ParameterError(flag, value, "must be finite")
    if not 0 < sample_ms <= 100:
        raise ParameterError("--sample-ms", sample_ms, "must be in (0, 100] ms")
    try:
        options = NmpcOptions(sample_s=sample_ms / 1e3, horizon_s=horizon_s, nodes=nodes)
        problem = BrakingProblem(v0=v0, slope_deg=slope_deg, TBmax=tbmax)
    except ParameterError as err:
        raise ParameterError(_FLAGS.get(err.field, err.field), err.value, err.rule) from None
    tire, car, _ = apply_overrides(
        parse_sets(args.set), tire=load_tire(args.tire), car=paper_quarter_car()
    )
    return problem, tire, car, options


def build(args) -> dict:
    """``tmeasy fmu --model nmpc-abs``: build ``args.out``; returns the JSON summary."""
    problem, tire, car, options = case_of(args)
    model = abs_fmu_model(problem, tire, car, options)
    path = build_sampled_fmu(args.out, model)
    summary = {
        "fmu": str(path),
        "model": "nmpc-abs",
        "model_identifier": model.identifier,
        "scheme": None,  # no integration: one step of the controller per sample
        "states": [],  # the controller's state is internal (the instance's)
        "sample_time_s": options.sample_s,
        "horizon_s": options.horizon_s,
        "nodes": options.nodes,
        "inputs": [v.name for v in model.inputs],
        "outputs": [v.name for v in model.outputs],
        "parameters": len(model.parameters),
    }
    if not args.json:
        print(
            f"wrote {path} ({model.identifier}: sample {1e3 * options.sample_s:g} ms,"
            f" N = {options.nodes}, H = {options.horizon_s:g} s; inputs"
            f" {', '.join(summary['inputs'])}; outputs {', '.join(summary['outputs'])};"
            f" {len(model.parameters)} tunable parameters)"
        )
    return summary


#: The entry point ``nmpc-abs = "ocp.control.fmu:FMU_PLUGIN"`` of ``tmeasy.fmu_models``.
FMU_PLUGIN = FmuPlugin(
    name="nmpc-abs",
    help="the NMPC braking controller of tmeasy abs, co-simulation only: each sample"
    " (--sample-ms, fixed; a communication step that is no whole number of samples is an"
    " FMI error) runs the friction estimator (EKF) and one real-time iteration on the"
    " inputs x, v, Omega, xe (the measured state) and TBmax; outputs TB_command (the"
    " brake torque to hold over the next sample), mu_estimate, the filtered state x_est,"
    " v_est, Omega_est, xe_est, the slips sxN_est and sxN_pred (one sample ahead), the"
    " QP's slack, accepted, gap and refused; parameters alpha, v_ref, x_ref (the scales of"
    " --v0), noise, mu_guess and the tire and car values of the controller's model.",
    options=OPTIONS,
    add_arguments=add_arguments,
    build=build,
    json_keys=("sample_time_s", "horizon_s", "nodes"),
    examples=(
        "tmeasy fmu --out abs.fmu --model nmpc-abs",
        "tmeasy fmu --out abs.fmu --model nmpc-abs --nodes 5 --horizon-s 0.04 --v0 15 --json",
    ),
)

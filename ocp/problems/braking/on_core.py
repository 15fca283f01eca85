"""The quarter car's minimum-distance stop described on the core: a step of its move.

:func:`braking_ocp` writes the braking problem of this folder as an
:class:`ocp.core.OptimalControlProblem`, with the NLP parameters P of
:func:`.problem.parameter_vector` (v0, alpha, TBmax, rate, the tire's and
the car's values) as the core problem's parameters, and its scales, bounds,
start speed and time bounds as quantities of P (:mod:`ocp.core.quantity`):
the same scales as :mod:`.scaling` (x by the point-mass distance, v by v0,
xe by FxM/cx, TB by TBmax, time by the point-mass stopping time), the same
free-rolling start (:func:`.problem.free_rolling_residual`, a start
constraint), v(tf) = Omega(tf) = 0, Omega >= 0, the slip variable with the
slip bound after the onset window (none for a stop shorter than
RELEASE_LENGTHS relaxation lengths of the tire, as :meth:`.solve.BrakingSolver.slip_free`),
the objective x(tf)/x_ref plus the control-change penalty.  So
:class:`ocp.core.CoreSolver` solves it with the core's transcription
(Radau IIA, time copies, structured derivatives) on the braking's mesh
(:func:`core_transcription`).

What differs from :class:`.solve.BrakingSolver`'s own NLP: the layout of w
(the core's: the whole start state, the end time's copies last), the slip
variable's lower bound (the forward-turning wheel only, where the braking's
NLP also bounds it at a wheel locked at 2 v0), the start's bounds and the
guess's slip (clipped at +-SIGMA_MAX/hx, the braking's at -2 v0/vN and
sxM/hx).
``python benchmarks/bench_braking_on_core.py`` compares the two over the
envelope's grid, one solve each on the default mesh (N = 60) from the same
start, one solver of each per tire and rate limit.  Measured (paper tire /
hmmwv; 212 / 220 cases, the 58 / 50 others refused by the physics):

- both solved: 202 / 216; their distances equal within 1e-6 in 176 / 191,
  the core's shorter by more in 15 / 17, longer in 11 / 8 (all but four /
  two of these 26 / 25 at 1, 40 or 60 m/s; at most 1.7 %).  They are local
  optima of one solve: from the braking NLP's optimum as its start the core
  stays at it or goes shorter (four of the longer cases: 40 m/s on mu 0.5
  to the same 200.315928 m, 1 m/s on -20 deg, mu 0.5 to 0.892621 against
  0.894985 m);
- only the braking's NLP solved 2 / 0, only the core 3 / 0;
- iterations, median 32 and 32 / 22 and 20.5 (p90 68 and 62 / 72 and 64);
  IPOPT time, median 0.198 and 0.186 s / 0.174 and 0.139 s.

That is the measure of whether the braking's search can move onto it.  The
search (:func:`.robust.solve_braking`), its baselines, warm starts,
sensitivities and the command line still use :class:`.solve.BrakingSolver`.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...core import (
    Constraint,
    Control,
    Cost,
    EndTime,
    Guess,
    OptimalControlProblem,
    SlipVariable,
    State,
    Transcription,
)
from ...core.options import TranscriptionOptions
from ...core.slip import SIGMA_MAX
from .guess import guess_run
from .model import torque_function
from .problem import BrakingProblem, free_rolling_residual, free_rolling_state, parameter_vector
from .scaling import nlp_parameter_layout, scales_function
from .solve import RELEASE_LENGTHS
from .transcription import slip_peak_factor

#: The bounds of the braking's NLP, in units of the scales (:func:`.transcription.bounds`).
X_BOUNDS, V_UPPER, XE_BOUND, TIME_BOUNDS = (-0.1, 10.0), 2.0, 3.0, (0.5, 20.0)
#: The onset window of a short stop [s]: longer than any stop, so every point is free.
WHOLE_STOP = 1e9


def braking_ocp(problem: BrakingProblem, tire, car) -> OptimalControlProblem:
    """The core problem of ``problem`` for ``tire`` (its structure) and ``car``.

    Its parameters are :func:`.problem.parameter_vector`'s, its values those of
    ``problem``, ``tire`` and ``car``.  Every scale, bound and window is a
    quantity of P, so one built :class:`ocp.core.CoreSolver` solves any v0,
    slope, TBmax, rate (with a rate limit or without: the structure), road
    friction mu and tire of the structure, as one BrakingSolver does.
    """
    layout = nlp_parameter_layout(tire)
    P0 = parameter_vector(problem, tire, car)
    p = ca.SX.sym("p", layout.size)
    sc = scales_function(tire)(P=p)
    alpha = layout.unpack(p)["alpha"]
    pt, pc = layout.part(p, "tire"), layout.part(p, "car")
    x, u = ca.SX.sym("x", 4), ca.SX.sym("u")
    F = torque_function(tire, problem.friction)
    model = ca.Function(
        "quarter_car", [x, u, p], [F(x, 0.0, u, alpha, pt, pc)[0]], ["x", "u", "p"], ["xdot"]
    )

    def of_p(name: str, expr) -> ca.Function:
        return ca.Function(name, [p], [expr])

    x0 = ca.SX.sym("x0", 4)
    rolling = free_rolling_residual(tire, problem.friction)(x0, alpha, pt, pc)
    states = (
        State(
            name="x",
            scale=of_p("x_ref", sc["x"]),
            lower=of_p("x_lower", X_BOUNDS[0] * sc["x"]),
            upper=of_p("x_upper", X_BOUNDS[1] * sc["x"]),
            start=0.0,
            unit="m",
        ),
        State(
            name="v",
            scale="v0",
            lower=0.0,
            upper=of_p("v_upper", V_UPPER * sc["v"]),
            start="v0",
            end=0.0,
            unit="m/s",
        ),
        State(name="Omega", scale=of_p("Omega_ref", sc["v"] / sc["r"]), end=0.0, unit="rad/s"),
        State(
            name="xe",
            scale=of_p("xe_ref", sc["xe"]),
            lower=of_p("xe_lower", -XE_BOUND * sc["xe"]),
            upper=of_p("xe_upper", XE_BOUND * sc["xe"]),
            unit="m",
        ),
    )
    rate = problem.rate is not None
    control = Control(
        name="TB",
        lower=of_p("TB_lower", -sc["TB"]),
        upper=0.0,
        rate="rate" if rate else None,
        start=0.0 if rate else None,
        unit="N m",
    )
    # a stop shorter than RELEASE_LENGTHS relaxation lengths FxM/(sxM*cx): free throughout
    short = sc["x"] < RELEASE_LENGTHS * sc["xe"] / (sc["sigma"] * sc["hx"])
    onset = ca.if_else(short, WHOLE_STOP, problem.onset_window)
    slip = SlipVariable(
        wheel="Omega",
        speed="v",
        radius=of_p("r", sc["r"]),
        vN=of_p("vN", sc["vN"]),
        hx=of_p("hx", sc["hx"]),
        peak_slip=of_p("sM", slip_peak_factor(problem.friction) * sc["sigma"] * sc["hx"]),
        onset=of_p("onset", onset),
        margin=problem.slip_margin,
        sigma_max=SIGMA_MAX,
        forward=True,
        variable=True,
    )
    X, T = ca.SX.sym("X", 4), ca.SX.sym("T")
    return OptimalControlProblem(
        model=model,
        states=states,
        controls=(control,),
        parameters=layout.names,
        values=tuple(float(v) for v in P0),
        end_time=EndTime(
            guess=float(scales_function(tire)(P=P0)["time"]),
            lower=of_p("tf_lower", TIME_BOUNDS[0] * sc["time"]),
            upper=of_p("tf_upper", TIME_BOUNDS[1] * sc["time"]),
            scale=of_p("t_ref", sc["time"]),
        ),
        cost=Cost(
            mayer=ca.Function("distance", [X, T, p], [X[0] / sc["x"]]),
            control_change=TranscriptionOptions().control_penalty,
        ),
        start=(
            Constraint(
                function=ca.Function("free_rolling", [x0, p], [rolling]), name="free rolling"
            ),
        ),
        slip=slip,
        name="braking",
    )


def core_transcription(options: TranscriptionOptions | None = None) -> Transcription:
    """The braking's mesh (nodes, degree, grading at the onset and the stop) for the core."""
    o = options or TranscriptionOptions()
    return Transcription(
        nodes=o.nodes, degree=o.degree, grading=o.grading, end_grading=o.end_grading
    )


def core_guess(problem: BrakingProblem, tire, car, kind: str = "slip_controller") -> Guess:
    """The braking's start (the slip controller's run, or the linear one) as a core Guess,
    starting from the free-rolling state as the braking's guess does (the linear run's
    first point is not free rolling)."""
    run = guess_run(problem, tire, car, kind)
    y = run.outputs
    x = np.vstack(
        [
            y["x [m]"],
            np.maximum(y["v [m/s]"], 0.0),
            np.maximum(y["r*Omega [m/s]"], 0.0) / car.r,
            y["xe [m]"],
        ]
    )
    x[:, 0] = free_rolling_state(problem, tire, car)
    return Guess(t=run.t, x=x, u=np.atleast_2d(y["TB [N m]"]), end_time=run.stopping_time_s)

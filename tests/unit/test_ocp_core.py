"""The core transcription on problems with known optima: a double integrator and a point mass."""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

from ocp.core import (
    Constraint,
    Control,
    CoreSolver,
    Cost,
    EndTime,
    Guess,
    OptimalControlProblem,
    State,
    Transcription,
    model_function,
    solve_ocp,
)
from ocp.verify import replay
from tmeasy_sym.errors import ParameterError, SolverError


def double_integrator(kind: str = "time", D: float = 4.0, T: float = 2.0, rate=None):
    """x'' = u, |u| <= amax: min time to (D, 0), or max distance in T (with v(T) free)."""
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u"), ca.SX.sym("p", 1)
    model = ca.Function("di", [x, u, p], [ca.vertcat(x[1], u)], ["x", "u", "p"], ["xdot"])
    X, Tm = ca.SX.sym("X", 2), ca.SX.sym("T")
    if kind == "time":
        mayer = ca.Function("T", [X, Tm, p], [Tm])
        states = (
            State(name="s", scale=D, start=0.0, end=D, unit="m"),
            State(name="v", scale=D, start=0.0, end=0.0, unit="m/s"),
        )
        end_time = EndTime(guess=1.3 * 2 * math.sqrt(D), lower=0.1, upper=50.0)
        cost = Cost(mayer=mayer, scale=2 * math.sqrt(D))
    else:
        mayer = ca.Function("d", [X, Tm, p], [-X[0]])
        states = (
            State(name="s", scale=T**2, start=0.0, unit="m"),
            State(name="v", scale=T, start=0.0, unit="m/s"),
        )
        end_time, cost = EndTime(value=T), Cost(mayer=mayer, scale=T**2 / 2)
    return OptimalControlProblem(
        model=model,
        states=states,
        controls=(
            Control(name="u", lower=-1.0, upper=1.0, rate=rate, start=0.0 if rate else None),
        ),
        parameters=("unused",),
        values=(0.0,),
        end_time=end_time,
        cost=cost,
        name="double_integrator",
    )


def linear_guess(T: float, D: float) -> Guess:
    t = np.linspace(0.0, T, 11)
    return Guess(t=t, x=np.vstack([D * t / T, np.full_like(t, D / T)]), u=np.zeros((1, 11)))


def test_min_time_double_integrator_is_bang_bang_at_two_sqrt_d():
    """T* = 2*sqrt(D/amax) (bang-bang, switching at T*/2), here D = 4: 4 s."""
    problem = double_integrator("time", D=4.0)
    solver = CoreSolver(problem, Transcription(nodes=20))
    sol = solver.solve(linear_guess(5.0, 4.0))
    assert sol.success, sol.message
    assert sol.iterations <= 40
    assert sol.end_time == pytest.approx(4.0, rel=1e-6)
    u = sol.rates[0]
    assert np.all(u[:9] > 0.99) and np.all(u[-9:] < -0.99)
    rep = replay(problem, sol)
    assert rep.end[0] == pytest.approx(4.0, rel=1e-6)
    assert rep.defect < 1e-6


def test_max_distance_point_mass_is_half_a_t_squared():
    """Full acceleration throughout: s(T) = T^2/2."""
    sol = solve_ocp(
        double_integrator("distance", T=2.0),
        linear_guess(2.0, 1.0),
        transcription=Transcription(nodes=10),
    )
    assert sol.state("s")[-1] == pytest.approx(2.0, rel=1e-7)
    assert np.allclose(sol.control("u"), 1.0, atol=1e-6)


def test_rate_limit_is_a_state_and_the_optimum_ramps():
    """|du/dt| <= 4 from u(0) = 0: u ramps to 1 in 0.25 s, s(T) = T^2/2 - (area lost)."""
    problem = double_integrator("distance", T=2.0, rate=4.0)
    sol = solve_ocp(problem, linear_guess(2.0, 1.0), transcription=Transcription(nodes=40))
    # u = 4t on [0, 0.25]: v(T) loses 0.125, s(T) loses int_0^0.25 (t - 2t^2)... = exact below
    lost = sum(0.5 * 0.25 * (2.0 - t) for t in [0.25 / 3])  # centroid of the ramp's deficit
    assert sol.state("s")[-1] == pytest.approx(2.0 - lost, rel=1e-4)
    assert np.max(np.abs(np.diff(sol.control("u")) / np.diff(sol.t))) <= 4.0 + 1e-6
    assert replay(problem, sol).defect < 1e-5


def test_path_and_lagrange_terms():
    """min int u^2 dt from rest to s = 1 at T = 1 with v(T) = 0: u = 6 - 12t, J = 12."""
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u"), ca.SX.sym("p", 1)
    model = ca.Function("di", [x, u, p], [ca.vertcat(x[1], u)], ["x", "u", "p"], ["xdot"])
    lagrange = ca.Function("L", [x, u, p], [u**2])
    speed = Constraint(
        function=ca.Function("g", [x, u, p], [x[1]]), lower=-10.0, upper=10.0, name="speed"
    )
    problem = OptimalControlProblem(
        model=model,
        states=(State(name="s", start=0.0, end=1.0), State(name="v", start=0.0, end=0.0)),
        controls=(Control(name="u", lower=-20.0, upper=20.0),),
        parameters=("unused",),
        values=(0.0,),
        end_time=EndTime(value=1.0),
        cost=Cost(lagrange=lagrange, scale=12.0),
        path=(speed,),
    )
    sol = solve_ocp(problem, linear_guess(1.0, 1.0), transcription=Transcription(nodes=60))
    assert sol.cost == pytest.approx(1.0, rel=2e-3)  # piecewise-constant u: O(1/N^2)


def test_model_function_maps_named_inputs():
    import tmeasy_sym as tm

    tire = tm.load_tire("paper")
    F = tm.quarter_car_torque_function(tire)
    model, names = model_function(
        F,
        state="state",
        derivative="ode",
        controls=("TD",),
        parameters={
            "alpha": ("alpha",),
            "p_tire": tm.parameter_names(tire),
            "p_car": tm.parameter_names(tm.paper_quarter_car()),
        },
        fixed={"TB": 0.0},
        outputs=("Fx",),
    )
    assert names[0] == "alpha" and names[-5:] == ("m", "Theta", "r", "g", "dN")
    P = np.r_[0.1, tm.tire_vector(tire), tm.car_vector(tm.paper_quarter_car())]
    state = [1.0, 10.0, 34.0, 0.001]
    ode, Fx = model(state, 300.0, P)
    ref = F(state, 300.0, 0.0, 0.1, tm.tire_vector(tire), tm.car_vector(tm.paper_quarter_car()))
    assert np.allclose(np.array(ode), np.array(ref[0])) and float(Fx) == float(ref[1])
    with pytest.raises(ParameterError, match=r"model inputs.*must be mapped"):
        model_function(F, state="state", derivative="ode", controls=("TD",), parameters={})
    with pytest.raises(ParameterError, match=r"p_car.*must name its 5 entries"):
        model_function(
            F,
            state="state",
            derivative="ode",
            controls=("TD",),
            parameters={"alpha": ["a"], "p_tire": tm.parameter_names(tire), "p_car": ["m"]},
            fixed={"TB": 0.0},
        )


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: State(name="x", scale=0.0), "x.scale"),
        (lambda: State(name="x", lower=1.0, upper=0.0), "x.lower = 1.0: must be <= x.upper"),
        (lambda: Control(name="u", lower=0.0, upper=math.inf), "u.upper"),
        (lambda: Control(name="u", lower=-1.0, upper=1.0, start=3.0), r"u.start = 3.0: must lie"),
        (lambda: EndTime(), "end_time.guess = None: a free end time needs a guess"),
        (lambda: Cost(scale=-1.0), "cost.scale"),
        (lambda: Transcription(nodes=1), "nodes"),
    ],
)
def test_bad_inputs_name_field_value_and_rule(make, match):
    with pytest.raises(ParameterError, match=match):
        make()


def test_problem_checks_the_model_sizes():
    problem = double_integrator("time")
    with pytest.raises(ParameterError, match="states = 1: must have 2 entries"):
        OptimalControlProblem(
            model=problem.model,
            states=problem.states[:1],
            controls=problem.controls,
            parameters=("unused",),
            values=(0.0,),
            end_time=problem.end_time,
            cost=problem.cost,
        )


def test_failed_solve_raises_naming_the_status():
    problem = double_integrator("time", D=4.0)
    # an end time bounded below the optimum makes the problem infeasible
    bad = OptimalControlProblem(
        model=problem.model,
        states=problem.states,
        controls=problem.controls,
        parameters=("unused",),
        values=(0.0,),
        cost=problem.cost,
        end_time=EndTime(guess=1.0, lower=0.5, upper=2.0),
    )
    with pytest.raises(SolverError, match="IPOPT: Infeasible"):
        solve_ocp(bad, linear_guess(1.0, 4.0), transcription=Transcription(nodes=10))


def test_structured_and_expanded_derivatives_agree():
    from ocp.core import SolverOptions

    problem = double_integrator("time", D=4.0)
    a = CoreSolver(problem, Transcription(nodes=16), SolverOptions(jit=False))
    b = CoreSolver(problem, Transcription(nodes=16), SolverOptions(derivatives="expanded"))
    sa, sb = a.solve(linear_guess(5.0, 4.0)), b.solve(linear_guess(5.0, 4.0))
    assert sa.iterations == sb.iterations
    np.testing.assert_allclose(sa.w, sb.w, atol=1e-9)


def test_end_time_scale_apart_from_its_value():
    """A fixed T whose time unit is not T itself (scale = 1 s, T = 2 s)."""
    problem = dataclasses.replace(
        double_integrator("distance", T=2.0), end_time=EndTime(value=2.0, scale=1.0)
    )
    sol = solve_ocp(problem, linear_guess(2.0, 1.0), transcription=Transcription(nodes=10))
    assert sol.t[-1] == 2.0 and sol.state("s")[-1] == pytest.approx(2.0, rel=1e-7)


LAYERS = ("core", "verify", "drive")
#: What a problem may take from another problem (each problem package's docstring says
#: what): nothing (``tmeasy braking --vehicle two-track`` finds the two-track stop's
#: command line through the entry point group ``tmeasy.braking_vehicles``).  What the
#: problems share (the Radau pieces, options, IPOPT settings, the
#: tire's peak, the replay's settings, the baselines' margin, the two-track vehicle's
#: model) is in the layers.  Every problem folder has its entry, and every pair listed
#: is used.
SHARED = {
    "braking": set(),
    "lane_change": set(),
    "launch": set(),
    "two_track_braking": set(),
}


def _ocp_imports(path, top):
    import ast

    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = ".".join(path.relative_to(top).with_suffix("").parts[:-1])
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                yield f"{base}.{node.module}" if node.module else base
            elif node.module:
                yield node.module
        elif isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)


def test_the_layers_import_no_problem():
    from pathlib import Path

    import ocp

    root = Path(ocp.__file__).parent
    # the top level holds only the package's __init__ and the folders
    assert sorted(p.name for p in root.glob("*.py")) == ["__init__.py"]
    allowed = tuple(f"ocp.{layer}" for layer in LAYERS)
    problems = {p.name for p in (root / "problems").iterdir() if (p / "__init__.py").exists()}
    assert problems == set(SHARED)
    seen = set()
    for layer in (*LAYERS, "problems"):
        for path in (root / layer).rglob("*.py"):
            own = path.relative_to(root / layer).parts[0] if layer == "problems" else None
            for name in _ocp_imports(path, root.parent):
                if name == "ocp" or name.startswith("ocp."):
                    parts = name.split(".")
                    if own and parts[:2] == ["ocp", "problems"] and len(parts) > 2:
                        if parts[2] != own:
                            where = path.relative_to(root)
                            assert parts[2] in SHARED[own], f"{where} imports {name}"
                            seen.add((own, parts[2]))
                        continue
                    assert name.startswith(allowed), f"{path.relative_to(root)} imports {name}"
    # the exceptions are real (a problem that stops taking from another leaves the list)
    assert seen == {(a, b) for a, shared in SHARED.items() for b in shared}


def test_control_change_penalty_smooths_the_switch():
    """Bang-bang has one jump of 2 (sum of squared changes 4); the penalty spreads it."""
    plain = double_integrator("time", D=4.0)
    smooth = dataclasses.replace(plain, cost=dataclasses.replace(plain.cost, control_change=0.05))
    a = solve_ocp(plain, linear_guess(5.0, 4.0), transcription=Transcription(nodes=20))
    b = solve_ocp(smooth, linear_guess(5.0, 4.0), transcription=Transcription(nodes=20))
    assert np.sum(np.diff(a.rates[0]) ** 2) == pytest.approx(4.0, abs=1e-3)
    assert np.sum(np.diff(b.rates[0]) ** 2) < 2.0
    assert 4.0 < b.end_time < 4.2


def test_a_control_scale_weighs_the_penalty_as_its_square():
    """Control(scale=s): the NLP carries u/s, so the penalty w*sum((du/s)^2) with s = 2 is
    the default scale's (max|bound| = 1) with w/4; without a penalty the optimum is the
    same; a scale that is no positive number is refused, naming it."""
    plain = double_integrator("time", D=4.0)

    def scaled(scale, weight):
        control = dataclasses.replace(plain.controls[0], scale=scale)
        cost = dataclasses.replace(plain.cost, control_change=weight)
        problem = dataclasses.replace(plain, controls=(control,), cost=cost)
        return solve_ocp(problem, linear_guess(5.0, 4.0), transcription=Transcription(nodes=20))

    a, b = scaled(2.0, 0.05), scaled(None, 0.05 / 4)
    assert a.end_time == pytest.approx(b.end_time, rel=1e-7)
    np.testing.assert_allclose(a.rates, b.rates, atol=1e-5)
    assert a.end_time < scaled(None, 0.05).end_time  # a weaker penalty: closer to 4
    assert scaled(0.25, 0.0).end_time == pytest.approx(4.0, rel=1e-6)
    with pytest.raises(ParameterError, match=r"u\.scale"):
        Control(name="u", lower=-1.0, upper=1.0, scale=0.0)
    named = dataclasses.replace(plain.controls[0], scale="unused")
    with pytest.raises(ParameterError, match=r"u\.scale.*> 0 at the default values"):
        dataclasses.replace(plain, controls=(named,))


def test_a_control_regularization_pulls_the_control_where_it_buys_little():
    """Control(regularization=w): w*sum(u_k^2) in the cost.  The most distance in T,
    cost -s(T)/(T^2/2), has u = 1 throughout; s(T) = sum u_k*h*(T - m_k) (m_k the
    interval's midpoint), so with w (a parameter, changed without a rebuild) the
    optimum is u_k = min(1, h*(T - m_k)/(w*T^2)): the last intervals ease off."""
    T, N, w = 2.0, 20, 0.02
    plain = double_integrator("distance", T=T)
    control = dataclasses.replace(plain.controls[0], regularization="unused")
    problem = dataclasses.replace(plain, controls=(control,))
    solver = CoreSolver(problem, Transcription(nodes=N))
    free = solver.solve(linear_guess(T, 2.0), P=[0.0])
    held = solver.solve(linear_guess(T, 2.0), P=[w])
    assert free.success and held.success
    np.testing.assert_allclose(free.rates[0], 1.0, atol=1e-6)
    h = T / N
    m = (np.arange(N) + 0.5) * h
    np.testing.assert_allclose(held.rates[0], np.minimum(1.0, h * (T - m) / (w * T**2)),
                               atol=1e-6)  # fmt: skip
    with pytest.raises(ParameterError, match=r"u\.regularization"):
        Control(name="u", lower=-1.0, upper=1.0, regularization=-1.0)


def test_mesh_grading_refines_the_start_and_the_end():
    tau = Transcription(
        nodes=50, grading=8.0, grading_width=0.03, end_grading=4.0, end_grading_width=0.02
    ).mesh()
    w = np.diff(tau)
    assert tau[0] == 0.0 and tau[-1] == 1.0 and np.all(w > 0)
    middle = w[len(w) // 2]
    assert w[0] == pytest.approx(middle / 9.0, rel=0.15)  # 1 + g0 at tau -> 0
    assert w[-1] == pytest.approx(middle / 5.0, rel=0.15)
    assert np.allclose(np.diff(Transcription(nodes=10).mesh()), 0.1)


def unstable_hold(lam: float = 10.0, T: float = 3.0, rate=None) -> OptimalControlProblem:
    """x' = lam*x + u from x(0) = 1, min int (x - 1)^2 dt: the optimum u = -lam holds
    x = 1, an equilibrium the open loop leaves at the rate lam."""
    x, u, p = ca.SX.sym("x", 1), ca.SX.sym("u"), ca.SX.sym("p", 1)
    model = ca.Function("hold", [x, u, p], [p[0] * x + u], ["x", "u", "p"], ["xdot"])
    lagrange = ca.Function("L", [x, u, p], [(x[0] - 1) ** 2])
    return OptimalControlProblem(
        model=model,
        states=(State(name="x", scale=1.0, start=1.0),),
        controls=(
            Control(
                name="u",
                lower=-2 * lam,
                upper=2 * lam,
                rate=rate,
                start=-lam if rate is not None else None,
            ),
        ),
        parameters=("lam",),
        values=(lam,),
        end_time=EndTime(value=T),
        cost=Cost(lagrange=lagrange, scale=1.0),
        name="unstable_hold",
    )


def test_tracking_replays_a_hold_the_open_loop_cannot_keep():
    from ocp.verify import Tracking

    problem = unstable_hold()
    t = np.linspace(0.0, 3.0, 11)
    init = Guess(t=t, x=np.ones((1, 11)), u=np.full((1, 11), -10.0))
    sol = solve_ocp(problem, init, transcription=Transcription(nodes=30))
    assert np.allclose(sol.state("x"), 1.0, atol=1e-6)
    open_loop = replay(problem, sol)
    assert open_loop.defect < 1e-6 and open_loop.tracking is None
    assert open_loop.max_correction is None
    tracked = replay(problem, sol, tracking=Tracking(state="x", control="u", gain=30.0))
    assert abs(tracked.end[0] - 1.0) < 1e-6 < abs(open_loop.end[0] - 1.0) * 1e-3
    assert tracked.max_correction < 1e-4
    assert tracked.defect < 1e-6


def test_tracking_a_rate_limited_control_moves_its_value_not_its_rate():
    from ocp.verify import Tracking

    problem = unstable_hold(rate=1000.0)
    t = np.linspace(0.0, 3.0, 11)
    init = Guess(t=t, x=np.ones((1, 11)), u=np.full((1, 11), -10.0))
    sol = solve_ocp(problem, init, transcription=Transcription(nodes=30))
    assert np.allclose(sol.state("x"), 1.0, atol=1e-6)
    open_loop = replay(problem, sol)
    tracked = replay(problem, sol, tracking=Tracking(state="x", control="u", gain=30.0))
    assert abs(tracked.end[0] - 1.0) < 1e-6 < abs(open_loop.end[0] - 1.0) * 1e-3
    assert tracked.max_correction < 1e-4
    # the control's state still follows the planned rates (about 0: u stays near -10)
    assert tracked.end[1] == pytest.approx(sol.u[0, -1], abs=1e-8)
    assert tracked.end[1] == pytest.approx(-10.0, abs=1e-4)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"state": "y", "control": "u", "gain": 1.0}, "tracking.state"),
        ({"state": "x", "control": "w", "gain": 1.0}, "tracking.control"),
        ({"state": "x", "control": "u", "gain": 0.0}, "gain"),
    ],
)
def test_tracking_names_a_state_and_a_control(kw, match):
    from ocp.verify import Tracking

    problem = unstable_hold()
    t = np.linspace(0.0, 3.0, 11)
    init = Guess(t=t, x=np.ones((1, 11)), u=np.full((1, 11), -10.0))
    sol = solve_ocp(problem, init, transcription=Transcription(nodes=10))
    with pytest.raises(ParameterError, match=match):
        replay(problem, sol, tracking=Tracking(**kw))

"""IDAS replay of a core solution's controls, and its multiple-shooting defects.

The NLP's answer is only as good as its mesh.  :func:`replay` integrates
the problem's own model with IDAS (SUNDIALS' variable-order BDF, error
controlled to one tolerance ``tol``) under the solution's controls, held
constant on each mesh interval (a rate-limited control integrated from its
rate), and reports

- the open loop from the NLP's start state over the whole horizon (its
  trajectory and end state), whose difference from the NLP's end state is
  the error of the discrete optimum as a prediction of the real system;
- the defects of multiple shooting: each interval integrated from the NLP's
  own state at its start, the end compared with the NLP's end of the
  interval, in units of the state scales: the mesh's local error.

The states are integrated in their scaled units (x/scale, as the NLP
carries them), so that the one absolute tolerance means the same for every
state; the time of each interval is scaled to [0, 1].

Tracking
--------
An optimum that holds a state where the open loop is unstable (a driven
wheel at the peak of its force, where dF/ds = 0 and beyond it the wheel
runs away) cannot be confirmed by the open loop: the replay's error grows
from rounding whatever the mesh, while the defects stay small.  With
``tracking`` (:class:`Tracking`) the replay closes one loop as a controller
would: control = plan + gain*(state_ref(t) - state), state_ref the NLP's
own collocation polynomial of that state, clipped to the control's bounds.
The replay then says whether the plan can be followed, and
``max_correction`` how far the control had to move from it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from tmeasy_sym.errors import IntegratorError, ParameterError
from tmeasy_sym.params.checks import require_positive
from tmeasy_sym.sundials import captured

from ..core.problem import OptimalControlProblem
from ..core.quantity import quantity
from ..core.solve import OcpSolution

#: Default tolerance (IDAS reltol, and abstol in units of the state scales).
TOLERANCE = 1e-8
#: Output points per mesh interval of the open loop.
SUBSTEPS = 4
#: Largest relative difference of a replayed and the discrete figure (a distance) on an
#: adequate mesh: the drive's default, the launch's, the braking problems'.
MESH_TOLERANCE = 1e-3
#: IDAS's settings of the braking problems' replays (their states in physical units:
#: the reltol is :data:`TOLERANCE`, the abstol their own).
IDAS_OPTIONS = {"reltol": TOLERANCE, "abstol": 1e-10, "max_num_steps": 200_000}
#: End of a stop's replay in units of its stop time tf (the last control held past tf).
END = 1.5


@dataclass(frozen=True, slots=True, kw_only=True)
class Tracking:
    """The replay's feedback (module docstring): ``control`` += ``gain``*(ref - ``state``).

    Attributes
    ----------
    state, control : str
        Names of a state and of a control.  A rate-limited control (a state of
        the NLP) keeps its planned rate; the correction is added to its value,
        so the applied control's own rate is not limited.
    gain : float
        Control units per state unit (e.g. N m per rad/s), > 0.
    """

    state: str
    control: str
    gain: float

    def __post_init__(self) -> None:
        require_positive("gain", self.gain)


@dataclass(frozen=True, slots=True, kw_only=True)
class Replay:
    """The replay of a solution (:func:`replay`).

    Attributes
    ----------
    t : ndarray
        Output times [s] of the open loop.
    x : ndarray
        The model's states along ``t`` (model units), rate-limited controls
        appended.
    end : ndarray
        The open loop's state at the end time.
    defect : float
        Largest multiple-shooting defect in units of the state scales [-].
    defect_state : str
        The state where it is.
    defect_time_s : float
        Start [s] of its interval.
    defects : ndarray
        Largest scaled defect of each interval.
    tolerance : float
    tracking : Tracking or None
        The feedback of the open loop (None: the plan's controls alone).
    max_correction : float or None
        With tracking, the largest |control - plan| at the output points
        (the control's units).
    z : ndarray
        The algebraic states along ``t`` (model units), as IDAS solves them on
        the open loop (0 rows for an ODE model).
    """

    t: np.ndarray
    x: np.ndarray
    end: np.ndarray
    defect: float
    defect_state: str
    defect_time_s: float
    defects: np.ndarray
    tolerance: float
    tracking: Tracking | None = None
    max_correction: float | None = None
    z: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))


def _lagrange(nodes: np.ndarray, tau):
    """The Lagrange basis on ``nodes`` at ``tau`` (symbolic or numeric), one entry per node."""
    basis = []
    for j, nj in enumerate(nodes):
        b = 1.0
        for m, nm in enumerate(nodes):
            if m != j:
                b = b * (tau - nm) / (nj - nm)
        basis.append(b)
    return basis


def _dae(
    problem: OptimalControlProblem,
    scales: np.ndarray,
    tracking=None,
    nodes=None,
    algebraic_scales=None,
):
    """The model in scaled states with time scaled by h: p = (h, u_nlp, P[, ref]).

    With ``tracking`` (``(Tracking, state index, control index)``) the tracked control
    is u + gain*(ref(tau) - state), clipped to its bounds, ref the Lagrange polynomial
    through the reference values ``ref`` at ``nodes``.  A model with algebraic states
    gets them as IDAS's z (scaled by ``algebraic_scales``), its residuals as ``alg``.
    """
    nm, nu = len(problem.states), len(problem.controls)
    rated = [i for i, c in enumerate(problem.controls) if c.rate is not None]
    z = ca.SX.sym("z", nm + len(rated))
    h, v = ca.SX.sym("h"), ca.SX.sym("v", nu)
    P = ca.SX.sym("P", len(problem.parameters))
    x = z * ca.DM(scales)
    u = [v[i] for i in range(nu)]
    for k, i in enumerate(rated):
        u[i] = x[nm + k]
    p, dae = [h, v, P], {"x": z}
    if tracking is not None:
        feedback, i, c = tracking
        tau, ref = ca.SX.sym("tau"), ca.SX.sym("ref", len(nodes))
        target = sum(b * ref[j] for j, b in enumerate(_lagrange(nodes, tau)))
        control = problem.controls[c]
        moved = u[c] + feedback.gain * (target - x[i])
        lo, hi = (quantity(q, problem.parameters, P) for q in (control.lower, control.upper))
        u[c] = ca.fmin(ca.fmax(moved, lo), hi)
        p.append(ref)
        dae["t"] = tau
    if problem.algebraic:
        za = ca.SX.sym("za", len(problem.algebraic))
        out = problem.model(x[:nm], za * ca.DM(algebraic_scales), ca.vertcat(*u), P)
        xdot = out[0]
        dae.update(z=za, alg=out[1] / ca.DM(algebraic_scales))
    else:
        xdot = problem.model(x[:nm], ca.vertcat(*u), P)
        xdot = xdot[0] if isinstance(xdot, (list, tuple)) else xdot
    rates = ca.vertcat(xdot, *[v[i] for i in rated])
    dae.update(p=ca.vertcat(*p), ode=h * rates / ca.DM(scales))
    return dae


def _tracked(problem: OptimalControlProblem, tracking: Tracking) -> tuple[int, int]:
    """Indices of the tracked state and control (ParameterError naming the field)."""
    states = [s.name for s in problem.states]
    controls = [c.name for c in problem.controls]
    if tracking.state not in states:
        raise ParameterError("tracking.state", tracking.state, f"must be one of {states}")
    if tracking.control not in controls:
        raise ParameterError("tracking.control", tracking.control, f"must be one of {controls}")
    return states.index(tracking.state), controls.index(tracking.control)


def replay(
    problem: OptimalControlProblem,
    solution: OcpSolution,
    *,
    tol: float = TOLERANCE,
    tracking: Tracking | None = None,
) -> Replay:
    """Replay ``solution``'s controls through ``problem``'s model (module docstring).

    Raises
    ------
    IntegratorError
        IDAS failed (names the interval and SUNDIALS' message).
    ParameterError
        ``tracking`` names no state or no control.
    """
    rated = [i for i, c in enumerate(problem.controls) if c.rate is not None]
    scales = np.array(  # at the solution's parameters (a scale may follow them)
        [problem.value(s.scale, solution.P) for s in problem.states]
        + [
            float(problem.controls[i].scale_at(problem.parameters, ca.DM(solution.P)))
            for i in rated
        ]
    )
    mesh, d = solution.mesh, (solution.t.size - 1) // (solution.mesh.size - 1)
    grid = np.linspace(0.0, 1.0, SUBSTEPS + 1)
    nodes = loop = None
    if tracking is not None:
        si, ci = _tracked(problem, tracking)
        loop = (tracking, si, ci)
        # the collocation points in tau of the first interval (the same in every one)
        nodes = (solution.t[: d + 1] - mesh[0]) / (mesh[1] - mesh[0])
        basis = np.array(_lagrange(nodes, grid)).T  # the reference at the output points
        control = problem.controls[ci]
        bounds = [problem.value(q, solution.P) for q in (control.lower, control.upper)]
        # the planned value: the control's, or the rate-limited control's state
        row = None if control.rate is None else len(problem.states) + rated.index(ci)
    alg_scales = np.array([problem.value(a.scale, solution.P) for a in problem.algebraic])
    dae = _dae(problem, scales, loop, nodes, alg_scales)
    opts = {"reltol": tol, "abstol": tol, "max_num_steps": 100_000}
    F = ca.integrator("replay", "idas", dae, 0.0, grid, opts)
    states = np.vstack([solution.x, solution.u[rated]]) / scales[:, None]
    starts = states[:, ::d][:, :-1]  # column 0 is t = 0, then every d-th point ends an interval
    ends = states[:, d::d]
    z = states[:, 0]
    # the algebraic states' guesses (IDAS makes them consistent): the NLP's at each start
    za_starts = solution.z[:, ::d][:, :-1] / alg_scales[:, None] if problem.algebraic else None
    za = None if za_starts is None else za_starts[:, 0]
    t_out, x_out, defects, where = [0.0], [z.copy()], [], []
    z_out: list = []  # the open loop's algebraic states (t = 0: IDAS's consistent ones)
    correction = 0.0
    for k in range(mesh.size - 1):
        h = mesh[k + 1] - mesh[k]
        p = np.r_[h, solution.rates[:, k], solution.P]
        if tracking is not None:
            ref = solution.x[si, k * d : (k + 1) * d + 1]
            p = np.r_[p, ref]
        try:
            args = {"x0": ca.horzcat(z, starts[:, k]), "p": ca.repmat(ca.DM(p), 1, 2)}
            if za is not None:
                args["z0"] = ca.horzcat(za, za_starts[:, k])
            with captured():
                both = F(**args)
        except RuntimeError as error:
            raise IntegratorError(f"replay interval {k} at t = {mesh[k]:.4g} s: {error}") from None
        xf = np.array(both["xf"])
        if tracking is not None:  # the control's move from the plan along the open loop
            plan = solution.rates[ci, k] if row is None else xf[row, : SUBSTEPS + 1] * scales[row]
            x_tr = xf[si, : SUBSTEPS + 1] * scales[si]
            moved = plan + tracking.gain * (basis @ ref - x_tr)
            u = np.clip(moved, *bounds)
            correction = max(correction, float(np.abs(u - plan).max()))
        z = xf[:, SUBSTEPS]
        if za is not None:
            zf = np.array(both["zf"])
            if k == 0:
                z_out.append(zf[:, 0])
            z_out.extend(zf[:, 1 : SUBSTEPS + 1].T)
            za = zf[:, SUBSTEPS]
        local = np.abs(xf[:, -1] - ends[:, k])
        defects.append(local.max())
        where.append(int(local.argmax()))
        t_out.extend(mesh[k] + h * grid[1:])
        x_out.extend(xf[:, 1 : SUBSTEPS + 1].T)
    defects = np.array(defects)
    worst = int(defects.argmax())
    names = [s.name for s in problem.states] + [problem.controls[i].name for i in rated]
    x = np.array(x_out).T * scales[:, None]
    if problem.algebraic:
        z_all = np.array(z_out).T * alg_scales[:, None]
    else:
        z_all = np.zeros((0, len(t_out)))
    return Replay(
        t=np.array(t_out),
        x=x,
        end=x[:, -1],
        defect=float(defects[worst]),
        defect_state=names[where[worst]],
        defect_time_s=float(mesh[worst]),
        defects=defects,
        tolerance=tol,
        tracking=tracking,
        max_correction=correction if tracking is not None else None,
        z=z_all,
    )

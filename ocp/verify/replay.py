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
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from tmeasy_sym.errors import IntegratorError
from tmeasy_sym.sundials import captured

from ..core.problem import OptimalControlProblem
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
    """

    t: np.ndarray
    x: np.ndarray
    end: np.ndarray
    defect: float
    defect_state: str
    defect_time_s: float
    defects: np.ndarray
    tolerance: float


def _dae(problem: OptimalControlProblem, scales: np.ndarray):
    """The model in scaled states with time scaled by h: p = (h, u_nlp, P)."""
    nm, nu = len(problem.states), len(problem.controls)
    rated = [i for i, c in enumerate(problem.controls) if c.rate is not None]
    z = ca.SX.sym("z", nm + len(rated))
    h, v = ca.SX.sym("h"), ca.SX.sym("v", nu)
    P = ca.SX.sym("P", len(problem.parameters))
    x = z * ca.DM(scales)
    u = [v[i] for i in range(nu)]
    for k, i in enumerate(rated):
        u[i] = x[nm + k]
    xdot = problem.model(x[:nm], ca.vertcat(*u), P)
    xdot = xdot[0] if isinstance(xdot, (list, tuple)) else xdot
    rates = ca.vertcat(xdot, *[v[i] for i in rated])
    return {"x": z, "p": ca.vertcat(h, v, P), "ode": h * rates / ca.DM(scales)}


def replay(
    problem: OptimalControlProblem, solution: OcpSolution, *, tol: float = TOLERANCE
) -> Replay:
    """Replay ``solution``'s controls through ``problem``'s model (module docstring).

    Raises
    ------
    IntegratorError
        IDAS failed (names the interval and SUNDIALS' message).
    """
    rated = [i for i, c in enumerate(problem.controls) if c.rate is not None]
    scales = np.array(
        [s.scale for s in problem.states] + [problem.controls[i].scale for i in rated]
    )
    dae = _dae(problem, scales)
    opts = {"reltol": tol, "abstol": tol, "max_num_steps": 100_000}
    grid = np.linspace(0.0, 1.0, SUBSTEPS + 1)
    F = ca.integrator("replay", "idas", dae, 0.0, grid, opts)
    mesh, d = solution.mesh, (solution.t.size - 1) // (solution.mesh.size - 1)
    states = np.vstack([solution.x, solution.u[rated]]) / scales[:, None]
    starts = states[:, ::d][:, :-1]  # column 0 is t = 0, then every d-th point ends an interval
    ends = states[:, d::d]
    z = states[:, 0]
    t_out, x_out, defects, where = [0.0], [z.copy()], [], []
    for k in range(mesh.size - 1):
        h = mesh[k + 1] - mesh[k]
        p = np.r_[h, solution.rates[:, k], solution.P]
        try:
            with captured():
                both = F(x0=ca.horzcat(z, starts[:, k]), p=ca.repmat(ca.DM(p), 1, 2))
        except RuntimeError as error:
            raise IntegratorError(f"replay interval {k} at t = {mesh[k]:.4g} s: {error}") from None
        xf = np.array(both["xf"])
        z = xf[:, SUBSTEPS]
        local = np.abs(xf[:, -1] - ends[:, k])
        defects.append(local.max())
        where.append(int(local.argmax()))
        t_out.extend(mesh[k] + h * grid[1:])
        x_out.extend(xf[:, 1 : SUBSTEPS + 1].T)
    defects = np.array(defects)
    worst = int(defects.argmax())
    names = [s.name for s in problem.states] + [problem.controls[i].name for i in rated]
    x = np.array(x_out).T * scales[:, None]
    return Replay(
        t=np.array(t_out),
        x=x,
        end=x[:, -1],
        defect=float(defects[worst]),
        defect_state=names[where[worst]],
        defect_time_s=float(mesh[worst]),
        defects=defects,
        tolerance=tol,
    )

"""The braking NLP laid out stage by stage, the form fatrop's structure detection takes.

fatrop (an ``nlpsol`` plugin of CasADi 3.8) solves an OCP through a Riccati
recursion.  Its ``structure_detection = "auto"`` reads the stages off the
constraint Jacobian (CasADi's ``fatrop_interface.cpp``); it needs

- the variables ordered x_0, u_0, x_1, u_1, ..., x_N,
- the constraints ordered stage by stage: first the gap-closing equalities
  x_{k+1} - F_k(x_k, u_k) = 0 (x_{k+1} with an identity, the first of them
  depending on a state of x_k), then the path constraints of stage k, which
  touch x_k and u_k only,
- a Hessian of the Lagrangian block-diagonal in the stages.

The NLP of :mod:`.transcription` does not qualify: its vector is
(tf_s, start, Z, U, T_1..T_{N-1}), the Radau residuals of interval k take
their start state from the collocation states of interval k - 1 (a
"constraint depending on a state of the previous interval"), and the control
penalty couples U_k and U_{k+1} in the objective.  The same NLP reordered:

- stage k's state x_k = (T_k, z_k, U_{k-1}): the time copy, the scaled state
  at the interval's start and the previous control (for the penalty); x_0 =
  (T_0, sigma0_s, xe0_s), the free values of the start;
- stage k's control u_k = (U_k, Z_k): the control and the d collocation
  states of interval k;
- gaps x_{k+1} = (T_k, Z_k[:, d-1], U_k): linear copies;
- path constraints of stage k: its Radau residuals, the free-rolling start
  (stage 0), the forward-turning wheel at its collocation points.

The copies (T_N, z_k for k >= 1, U_{k-1}) carry no bounds: every bound sits on
the one variable of the original NLP it belongs to, so that the two NLPs have
the same solution and the same multipliers of the common constraints.
:class:`StageNlp` maps vectors between the two layouts.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from tmeasy_sym.params.parameters import TireParameters

from ...core.structured import BlockNlp, Layout
from ...core.transcription import mesh
from .problem import free_rolling_residual, parameter_vector
from .scaling import (
    nlp_parameter_layout,
    parameter_count,
    physical_state,
    scales,
    split_parameters,
)
from .solve import trajectories
from .transcription import interval_function, start_state


@dataclass(frozen=True, slots=True)
class StageNlp:
    """The stage-wise NLP and its maps to and from :class:`ocp.core.structured.Layout`.

    Attributes
    ----------
    nlp : dict
        ``{x, p, f, g}`` (SX) for ``nlpsol``.
    source : ndarray of int
        For each stage-wise variable, the index in the original vector w of
        the variable it equals (copies share their source).
    primary : ndarray of bool
        The stage-wise variable that carries its source's bounds (one per
        source).
    row_source : ndarray of int
        For each stage-wise constraint, the row of the original g it is, or
        -1 for a copy's gap (no counterpart).
    equality : ndarray of bool
        Which stage-wise constraints are equalities (fatrop's ``equality``).
    parts : BlockNlp
        The same NLP as interval blocks and the rest (:mod:`ocp.core.structured`),
        whose g = (residuals, rest) ...
    order : ndarray of int
        ... gives the stage-wise g as ``g[order]``.
    """

    nlp: dict
    source: np.ndarray
    primary: np.ndarray
    row_source: np.ndarray
    equality: np.ndarray
    parts: BlockNlp
    order: np.ndarray

    @property
    def size(self) -> int:
        """Number of stage-wise variables."""
        return self.source.size

    def vector(self, w) -> np.ndarray:
        """The stage-wise vector of an original vector ``w``."""
        return np.asarray(w, dtype=float).ravel()[self.source]

    def original(self, y) -> np.ndarray:
        """The original vector of a stage-wise ``y`` (its primary entries)."""
        out = np.empty(self.source.size - np.count_nonzero(~self.primary))
        out[self.source[self.primary]] = np.asarray(y, dtype=float).ravel()[self.primary]
        return out

    def variable_bounds(self, lbx, ubx) -> tuple[np.ndarray, np.ndarray]:
        """Stage-wise (lbx, ubx) of original ones: the copies free.

        A fixed variable (lbx = ubx: v and sigma at the stop) is free here:
        the equality rows of the last stage hold it (fatrop's interior point
        needs an inside of every bound).
        """
        lbx, ubx = np.asarray(lbx, dtype=float), np.asarray(ubx, dtype=float)
        bounded = self.primary & (lbx[self.source] < ubx[self.source])
        lo = np.where(bounded, lbx[self.source], -np.inf)
        hi = np.where(bounded, ubx[self.source], np.inf)
        return lo, hi

    def constraint_bounds(self, lbg, ubg) -> tuple[np.ndarray, np.ndarray]:
        """Stage-wise (lbg, ubg) of original ones (the copies' gaps are 0 = 0)."""
        rows = np.maximum(self.row_source, 0)
        copy = self.row_source < 0
        lo = np.where(copy, 0.0, np.asarray(lbg, dtype=float)[rows])
        hi = np.where(copy, 0.0, np.asarray(ubg, dtype=float)[rows])
        return lo, hi

    def multipliers(self, lam_g, n_g: int) -> np.ndarray:
        """The original NLP's constraint multipliers of stage-wise ones."""
        out = np.zeros(n_g)
        keep = self.row_source >= 0
        out[self.row_source[keep]] = np.asarray(lam_g, dtype=float).ravel()[keep]
        return out

    def stage_multipliers(self, lam_g) -> np.ndarray:
        """Stage-wise constraint multipliers of the original ones (copies' gaps 0)."""
        lam = np.asarray(lam_g, dtype=float).ravel()
        return np.where(self.row_source >= 0, lam[np.maximum(self.row_source, 0)], 0.0)


def build_stage_nlp(
    tire: TireParameters,
    rate_limited: bool,
    nodes: int,
    degree: int,
    grading: tuple[float, float],
    control_penalty: float,
    friction=None,
) -> StageNlp:
    """The braking NLP of :func:`.transcription.build_parts`, stage by stage (module doc).

    ``nlp`` is MX, g = the rows of ``parts.nlp()["g"]`` in the order ``order``
    (``parts``: the same NLP as interval blocks and the rest, for
    :mod:`ocp.core.structured`'s derivatives).
    """
    ns = 5 if rate_limited else 4
    layout, N, d = Layout(nodes, degree, ns), nodes, degree
    nz = ns * d * N
    z_index = 1 + layout.start + np.arange(nz).reshape(N, d, ns)  # [k, j, state]
    u_index = 1 + layout.start + nz + np.arange(N)
    t_index = np.r_[0, layout.size - N + 1 + np.arange(N - 1)]
    # Variables stage by stage: (name, k, size, original indices, primary).
    columns = [("T", 0, 1, t_index[:1], True), ("start", 0, 2, [1, 2], True),
               ("U", 0, 1, u_index[:1], True), ("Z", 0, ns * d, z_index[0], True)]  # fmt: skip
    for k in range(1, N + 1):
        columns += [("T", k, 1, t_index[min(k, N - 1) : min(k, N - 1) + 1], k < N),
                    ("z", k, ns, z_index[k - 1, d - 1], False),
                    ("u_prev", k, 1, u_index[k - 1 : k], False)]  # fmt: skip
        if k < N:
            columns += [("U", k, 1, u_index[k : k + 1], True), ("Z", k, ns * d, z_index[k], True)]
    size = sum(c[2] for c in columns)
    w, P = ca.MX.sym("w", size), ca.MX.sym("P", parameter_count(tire))
    at, offset = {}, 0
    for name, k, n, _, _ in columns:
        at[name, k] = w[offset : offset + n]
        offset += n
    source = np.concatenate([np.ravel(c[3]) for c in columns]).astype(int)
    primary = np.concatenate([[c[4]] * c[2] for c in columns])

    T = [at["T", k] for k in range(N + 1)]
    z = [start_state(rate_limited, at["start", 0])] + [at["z", k] for k in range(1, N + 1)]
    U = [at["U", k] for k in range(N)]
    Z = [ca.reshape(at["Z", k], ns, d) for k in range(N)]
    sc = scales(tire, P)
    pt, pc = split_parameters(tire, P)
    alpha = nlp_parameter_layout(tire).unpack(P)["alpha"]
    ratio = sc["sigma"] * sc["vN"] / sc["v"]
    # Rows of the original g: residuals (ns*d per interval), chain, rolling, forward.
    n_res = ns * d * N
    chain_row, rolling_row = n_res + np.arange(N - 1), n_res + N - 1
    forward_row = n_res + N + 1 + np.arange(d * N).reshape(N, d)  # the last one unused

    # The rest (everything but the residuals) in stage order; ``order`` interleaves.
    rest, row_source, equality, order = [], [], [], []
    n_rest = 0

    def add(expr, rows, equal):
        nonlocal n_rest
        rest.append(expr)
        row_source.extend(np.ravel(rows).astype(int))
        equality.extend([equal] * expr.numel())
        order.extend(n_res + n_rest + np.arange(expr.numel()))
        n_rest += expr.numel()

    f = 0
    rolling = free_rolling_residual(tire, friction)
    for k in range(N):
        add(T[k + 1] - T[k], chain_row[k : k + 1] if k < N - 1 else [-1], True)
        add(z[k + 1] - Z[k][:, d - 1], [-1] * ns, True)
        add(at["u_prev", k + 1] - U[k], [-1], True)
        rows = k * ns * d + np.arange(ns * d)  # this interval's residuals
        row_source.extend(rows)
        equality.extend([True] * rows.size)
        order.extend(rows)
        if k == 0:
            add(rolling(physical_state(z[0], sc), alpha, pt, pc), rolling_row + np.arange(2), True)
        else:
            f += control_penalty * (U[k] - at["u_prev", k]) ** 2
        last = d - 1 if k == N - 1 else d
        add((Z[k][1, :last] + Z[k][2, :last] * ratio).T, forward_row[k, :last], False)
    # The stop v = sigma = 0 (fixed bounds of the original NLP) as equalities of stage N.
    add(z[N][1:3], [-1, -1], True)
    f += Z[N - 1][0, d - 1]
    dtau = ca.DM(np.diff(mesh(nodes, grading))).T
    block = interval_function(tire, rate_limited, degree, friction)
    args = (ca.horzcat(*z[:N]), ca.horzcat(*Z), ca.horzcat(*U), ca.horzcat(*T[:N]), dtau, P)
    parts = BlockNlp(w=w, p=P, f=f, block=block, args=args, rest=ca.vertcat(*rest), nodes=N,
                     label="the quarter-car interval block")  # fmt: skip
    order = np.asarray(order, dtype=int)
    g = ca.vertcat(parts.residuals(), parts.rest)[order.tolist()]
    return StageNlp(
        nlp={"x": w, "p": P, "f": f, "g": g},
        source=source,
        primary=primary,
        row_source=np.asarray(row_source, dtype=int),
        equality=np.asarray(equality, dtype=bool),
        parts=parts,
        order=order,
    )


#: fatrop's return_status of a converged solve (its "return_flag" 0).
FATROP_SUCCESS = ("0", "Solve_Succeeded")


class StageSolver:
    """fatrop (or IPOPT) on the stage-wise NLP of a :class:`~.solve.BrakingSolver`'s.

    Same mesh, bounds, start and guess as ``braking``; CasADi's derivatives
    of the NLP expanded to SX (fatrop's ``nlpsol`` takes no ``jac_g`` /
    ``hess_lag`` of ours: "Unknown option: hess_lag").  For comparisons
    (``benchmarks/bench_ocp.py --fatrop``), not a solver of the public API:
    the measurement in docs/ocp.md ("fatrop") found it slower than
    :class:`~.solve.BrakingSolver`.

    Parameters
    ----------
    braking : BrakingSolver
        Its tire structure, rate limit, transcription and options (tol,
        max_iter, mu_init) are used; no friction profile.
    tire : TireParameters
    solver : str
        "fatrop" (default) or "ipopt".
    """

    def __init__(self, braking, tire: TireParameters, solver: str = "fatrop") -> None:
        if solver not in ("fatrop", "ipopt"):
            raise ValueError(f"solver {solver!r}: must be fatrop or ipopt")
        t, o = braking.transcription, braking.options
        self.braking, self.tire, self.name = braking, tire, solver
        self.stage = build_stage_nlp(tire, braking.rate_limited, t.nodes, t.degree,
                                     t.mesh_grading, t.control_penalty)  # fmt: skip
        opts = {"expand": True, "print_time": False}
        if solver == "fatrop":
            fatrop = {"tol": o.tol, "mu_init": o.mu_init, "max_iter": o.max_iter,
                      "print_level": o.print_level}  # fmt: skip
            opts.update(structure_detection="auto", equality=self.stage.equality.tolist(),
                        fatrop=fatrop)  # fmt: skip
        else:
            opts["ipopt"] = o.ipopt_options()
        self.solver = ca.nlpsol("braking_stages", solver, self.stage.nlp, opts)

    def solve(self, problem, *, tire, car, initial=None) -> dict:
        """One solve from ``initial`` (an original vector w; default the guess).

        Returns {iterations, solve_s, distance_m, status, success, w}: ``w``
        the solution as an original vector.
        """
        bs = self.braking
        P = parameter_vector(problem, tire, car)
        sc = bs.numeric_scales(P)
        w0 = bs.guess(problem, tire=tire, car=car, sc=sc) if initial is None else initial
        b = bs.bounds(sc, problem, bs.slip_free(problem, w0, sc))
        lbx, ubx = self.stage.variable_bounds(b["lbx"], b["ubx"])
        lbg, ubg = self.stage.constraint_bounds(b["lbg"], b["ubg"])
        start = time.perf_counter()
        sol = self.solver(x0=self.stage.vector(w0), p=P, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        elapsed = time.perf_counter() - start
        stats = self.solver.stats()
        w = self.stage.original(np.array(sol["x"]).ravel())
        status = str(stats["return_status"])
        return {
            "iterations": int(stats["iter_count"]),
            "solve_s": elapsed,
            "distance_m": float(trajectories(bs, tire, P, sc, w)[1]["x [m]"][-1]),
            "status": status,
            "success": status in FATROP_SUCCESS or status == "Solved_To_Acceptable_Level",
            "w": w,
        }


def fatrop_available() -> bool:
    """Whether CasADi has its fatrop ``nlpsol`` plugin (the PyPI wheels of 3.8 do)."""
    return bool(ca.has_nlpsol("fatrop"))

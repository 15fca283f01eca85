"""The NLP of a core problem: objective, constraints and their bounds.

:func:`build` lays out w and g (:mod:`ocp.core.transcription`'s docstring)
as a :class:`ocp.core.structured.BlockNlp` (the Radau interval the block, so the
structured derivatives of :mod:`ocp.core.structured` apply), and
:class:`Bounds` gives lbx, ubx, lbg, ubg for numeric parameters P: the slip
bound, the start and end values of the slip variable move with P.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from tmeasy_sym.errors import ParameterError

from .problem import OptimalControlProblem
from .quantity import is_number, quantity
from .slip import slip_variable, speed_states, speed_value
from .structured import BlockNlp
from .transcription import Layout, Scaled, Transcription, quadrature_weights, radau_interval


@dataclass(frozen=True, slots=True)
class Rows:
    """Bounds of the constraint rows after the residuals, as (name, lower, upper) blocks."""

    blocks: tuple[tuple[str, np.ndarray, np.ndarray], ...]

    def lower(self) -> np.ndarray:
        return np.concatenate([b[1] for b in self.blocks] or [np.zeros(0)])

    def upper(self) -> np.ndarray:
        return np.concatenate([b[2] for b in self.blocks] or [np.zeros(0)])


def _rows(constraint, n_cols: int) -> tuple[str, np.ndarray, np.ndarray]:
    n = constraint.function.numel_out(0)
    lo = np.broadcast_to(np.asarray(constraint.lower, dtype=float), (n,))
    hi = np.broadcast_to(np.asarray(constraint.upper, dtype=float), (n,))
    if np.any(lo > hi):
        raise ParameterError(f"{constraint.name}.lower", constraint.lower, "must be <= upper")
    return constraint.name, np.tile(lo, n_cols), np.tile(hi, n_cols)


def _named(rows: str, label: str) -> str:
    """A block's name: ``rows``, with the slip's label where there are several."""
    return rows if label == "slip" else f"{rows} ({label})"


def _one_sided(n: int, upper: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) of n rows <= 0 (``upper``) or >= 0."""
    if upper:
        return np.full(n, -np.inf), np.zeros(n)
    return np.zeros(n), np.full(n, np.inf)


def path_columns(problem: OptimalControlProblem, layout: Layout) -> np.ndarray:
    """Collocation columns with path constraints: all but the last where end values sit
    (a bound and a path constraint on one node would break LICQ)."""
    ends = problem.end or any(s.end is not None for s in problem.states)
    return np.arange(layout.columns - (1 if ends else 0))


def placed_state(problem: OptimalControlProblem, transcription: Transcription) -> int | None:
    """The index of the state the mesh is placed in (None: a mesh in time), checked
    against the problem.

    Raises
    ------
    ParameterError
        A fixed end time, a state that is none of the problem's (or a slip's
        wheel), a start or end value of it other than the first or last mesh
        point, bounds that exclude a mesh point, or a slip bound's onset window
        (a time, which a placed mesh does not know beforehand).
    """
    windows = [(f"{c.name}.window", c.window) for c in problem.path if c.window is not None]
    if problem.cost.window is not None:
        windows.append(("cost.window", problem.cost.window))
    if not transcription.is_placed:
        for name, window in windows:
            rule = "a window needs a mesh placed in a state (Transcription.placed)"
            raise ParameterError(name, window, rule)
        return None
    name, pts = transcription.mesh_state, transcription.mesh_points
    if not problem.end_time.free:
        rule = "must be free with a placed mesh (each interval's duration is free)"
        raise ParameterError("end_time.value", problem.end_time.value, rule)
    names = [s.name for s in problem.states]
    wheels = [slip.wheel for slip in problem.slips]
    if name not in names or name in wheels:
        rule = f"must be a state that is no slip's wheel ({names})"
        raise ParameterError("mesh_state", name, rule)
    state = problem.states[names.index(name)]
    for which, point in (("start", pts[0]), ("end", pts[-1])):
        value = getattr(state, which)
        if value is not None and not (is_number(value) and float(value) == point):
            rule = f"must be None or the {which}'s mesh point {point!r} (the mesh fixes it)"
            raise ParameterError(f"{name}.{which}", value, rule)
    lo, hi = state.lower, state.upper
    if (is_number(lo) and lo > pts[0]) or (is_number(hi) and hi < pts[-1]):
        rule = f"must contain the mesh points [{pts[0]!r}, {pts[-1]!r}]"
        raise ParameterError(f"{name}.lower/upper", (lo, hi), rule)
    for label, slip in problem.slip_labels():
        if slip.margin is not None:
            rule = "must be None with a placed mesh (the onset window is a time)"
            raise ParameterError(f"{label}.margin", slip.margin, rule)
    for field_name, window in windows:
        window_intervals(field_name, window, transcription)
    return names.index(name)


def window_intervals(name: str, window, transcription: Transcription) -> tuple[int, int]:
    """(first, end) of the intervals first ... end - 1 between a window's mesh points.

    Raises
    ------
    ParameterError
        An end of the window that is no mesh point (naming ``name``).
    """
    pts = np.asarray(transcription.mesh_points)
    span = pts[-1] - pts[0]
    ends = []
    for end in window:
        k = int(np.argmin(np.abs(pts - end)))
        if abs(pts[k] - end) > 1e-9 * span:
            rule = f"its ends must be mesh points (the nearest to {end!r} is {pts[k]!r})"
            raise ParameterError(name, window, rule)
        ends.append(k)
    return ends[0], ends[1]


def window_columns(constraint, transcription: Transcription) -> np.ndarray:
    """Collocation columns where a windowed path constraint holds on a placed mesh:
    those of the intervals between its mesh points a and b, and the node of a
    (the end column of the interval before; none where a is the first point)."""
    d = transcription.degree
    first, last = window_intervals(f"{constraint.name}.window", constraint.window, transcription)
    cols = np.arange(first * d, last * d)
    return np.r_[first * d - 1, cols] if first > 0 else cols


def speed_scale(slip, sc: Scaled, P):
    """The scale [m/s] of a slip variable's speed Function v(x, p): the largest
    |dv/dx_i|*scale_i at x = the states' scales (for a corner's vx - r*y_i: vx's scale).
    The rows "wheel turns forward" are divided by it, as by the speed state's scale where
    the speed is a state: in m/s they were some 15 times larger than the NLP's other rows
    on the lane change, whose iterations from the centre path fell from 128 to 68 (its
    own NLP, dividing by v_ref: 64)."""
    pr = sc.problem
    nm = len(pr.states)
    scales = sc.state_scales(P)[:nm]
    xs = ca.SX.sym("x", nm)
    ps = ca.SX.sym("p", len(pr.parameters))
    jac = ca.Function("dv_dx", [xs, ps], [ca.jacobian(slip.speed(xs, ps), xs)])
    largest = ca.mmax(ca.fabs(jac(scales, P)).T * scales)
    return ca.if_else(largest > 0, largest, 1.0)  # a speed no state moves: m/s


def physical_function(sc: Scaled, ns: int, nu: int, npar: int) -> ca.Function:
    """``(z, u, P) -> (x, u)`` in the model's units (:meth:`Scaled.physical`), in SX.

    It was an MX Function, which its map ran column by column through CasADi's virtual
    machine: on the lane change's 195 columns (``bench_lane_change_on_core.py``) f took
    3.5 ms a call, grad f 3.6 ms and g 9.5 ms, in SX 0.9, 1.0 and 6.7 ms, with the same
    iterations and answers.  (A Function of the scales or speeds that is MX, even a
    Callback, enters SX as a call node.)
    """
    z, v, P = ca.SX.sym("z", ns), ca.SX.sym("u", nu), ca.SX.sym("P", npar)
    return ca.Function("physical", [z, v, P], list(sc.physical(z, v, P)))


def build(problem: OptimalControlProblem, transcription: Transcription):
    """``(parts, layout, scaled, rows)``: the NLP of ``problem``."""
    placed = placed_state(problem, transcription) is not None
    sc = Scaled.of(problem)
    ns, nu, N, d = len(sc.scales), len(problem.controls), transcription.nodes, transcription.degree
    layout = Layout(N, d, ns, nu, problem.end_time.free)
    w, P = ca.MX.sym("w", layout.size), ca.MX.sym("P", len(problem.parameters))
    z0, Z, U, T = layout.split(w)
    if T is None:  # T in time_scale units (numbers, or an expression of P)
        fixed = quantity(problem.end_time.value, problem.parameters, P)
        T = ca.DM.ones(1, N) * (fixed / sc.time_scale_at(P))
    ends = Z[:, d - 1 :: d]
    zs = ca.horzcat(z0, ends[:, : N - 1])
    dtau = np.diff(transcription.mesh())
    rhs = sc.rhs()
    block = radau_interval(rhs, d, sc.algebraic)
    cols = path_columns(problem, layout)
    Ucol = ca.repmat(U, d, 1)
    Ucol = ca.reshape(Ucol, nu, d * N)  # the interval's control at each of its points
    phys = physical_function(sc, ns, nu, P.numel())
    X, Uphys = phys.map(d * N)(Z, Ucol, P)
    rest, blocks = [], []
    if sc.algebraic:  # the algebraic states at t = 0 are consistent with the start
        rest.append(rhs(z0, U[:, 0], P)[len(sc.scales) - sc.algebraic :])
        blocks.append(("algebraic start", np.zeros(sc.algebraic), np.zeros(sc.algebraic)))
    if placed:  # the end time, the sum of the free durations, within its bounds
        rest.append(T @ ca.DM(dtau))
        blocks.append(("end time", np.zeros(1), np.full(1, np.inf)))
    elif problem.end_time.free:
        rest.append((T[0, 1:] - T[0, :-1]).T)
        blocks.append(("time copies", np.zeros(N - 1), np.zeros(N - 1)))
    names = tuple(st.name for st in problem.states)
    for label, slip in problem.slip_labels():
        sv = slip.values(problem.parameters, P)
        wh = problem.index(slip.wheel)
        if not slip.variable and slip.margin is not None:
            s = problem.index(slip.speed)
            sb = (1.0 - slip.margin) * sv["sM"] / sv["hx"]
            rows = X[wh, cols] * sv["r"] * (1 - sb * sv["hx"]) - X[s, cols] - sb * sv["vN"]
            rest.append(rows.T / sc.state_scale(s, P))
            blocks.append((_named("slip bound", label), *_one_sided(cols.size, upper=True)))
        if slip.variable and slip.forward:  # v + sigma*vN >= 0, over the speed's scale
            if slip.speed_state:
                s = problem.index(slip.speed)
                speed, unit = Z[s, cols] * sc.state_scale(s, P), sc.state_scale(s, P)
            else:
                speed = speed_value(slip, names, X[:, cols], P)
                unit = speed_scale(slip, sc, P)
            rows = speed + Z[wh, cols] * sc.state_scale(wh, P) * sv["vN"]
            rest.append((rows / unit).T)
            blocks.append((_named("wheel turns forward", label), *_one_sided(cols.size)))
    for i, c in enumerate(problem.controls):  # slew limits: steps within slew*h
        if c.slew is None:
            continue
        h = T * ca.DM(dtau).T * sc.time_scale_at(P)  # the durations [s]
        cs = sc.control_scale(i, P)
        reach = (
            ca.horzcat(h[0, :1], 0.5 * (h[0, :-1] + h[0, 1:]))
            * quantity(c.slew, problem.parameters, P)
            / cs
        )
        steps = ca.diff(U[i, :], 1, 1)
        if c.start is not None:
            first = U[i, :1] - quantity(c.start, problem.parameters, P) / cs
            steps = ca.horzcat(first, steps)
        else:
            reach = reach[0, 1:]
        rest.append(ca.vertcat((reach - steps).T, (reach + steps).T))
        blocks.append((f"slew ({c.name})", *_one_sided(2 * steps.numel())))
    for c in problem.path:
        at = cols if c.window is None else np.intersect1d(window_columns(c, transcription), cols)
        rest.append(ca.vec(c.function.map(at.size)(X[:, at], Uphys[:, at], P)))
        blocks.append(_rows(c, at.size))
    x0, _ = sc.physical(z0, U[:, 0], P)
    xT, _ = sc.physical(ends[:, -1], U[:, -1], P)
    for c in problem.start:
        rest.append(c.function(x0, P))
        blocks.append(_rows(c, 1))
    for c in problem.end:
        rest.append(c.function(xT, P))
        blocks.append(_rows(c, 1))
    cost = problem.cost
    time_scale = sc.time_scale_at(P)
    Tphys = (T @ ca.DM(dtau) if placed else T[0, -1]) * time_scale
    f = 0
    if cost.mayer is not None:
        f += cost.mayer(xT, Tphys, P)
    if cost.initial is not None:
        f += cost.initial(x0, P)
    if cost.lagrange is not None:
        L = cost.lagrange.map(d * N)(X, Uphys, P)
        weights = (dtau[:, None] * quadrature_weights(d)[None, :]).ravel()
        if cost.window is not None:  # only the intervals between the window's points
            first, end = window_intervals("cost.window", cost.window, transcription)
            inside = (np.arange(N) >= first) & (np.arange(N) < end)
            weights = weights * np.repeat(inside, d)
        Tcol = ca.reshape(ca.repmat(T, d, 1), 1, d * N)
        f += time_scale * ca.sum2(L * Tcol * ca.DM(weights).T)
    f = f / cost.scale
    if cost.control_change:
        f += cost.control_change * ca.sumsqr(ca.diff(U, 1, 1))
    for i, c in enumerate(problem.controls):
        if not (is_number(c.regularization) and c.regularization == 0):
            weight = quantity(c.regularization, problem.parameters, P)
            f += weight * ca.sumsqr(U[i, :])
    parts = BlockNlp(
        w=w,
        p=P,
        f=f,
        block=block,
        args=(zs, Z, U, T, ca.DM(dtau).T, P),
        rest=ca.vertcat(*rest) if rest else ca.MX(0, 1),
        nodes=N,
        label=f"the {problem.name} interval block",
    )
    return parts, layout, sc, Rows(tuple(blocks))


class Bounds:
    """lbx, ubx, lbg, ubg of the NLP for numeric parameters P."""

    def __init__(self, problem, transcription: Transcription, layout: Layout, sc: Scaled, rows):
        self.problem, self.transcription, self.layout, self.sc = problem, transcription, layout, sc
        n_res = layout.states * layout.columns
        self.rows = rows
        self.lbg = np.concatenate([np.zeros(n_res), rows.lower()])
        self.ubg = np.concatenate([np.zeros(n_res), rows.upper()])

    def columns_in_onset(self, P, start_time: float | None = None, slip=None) -> np.ndarray:
        """Collocation columns at t <= onset of ``slip`` (default: the first) at the
        numeric ``P``, on the start's time scale: the fixed T, else ``start_time`` (the
        start's end time; default the end time's guess)."""
        pr, et = self.problem, self.problem.end_time
        onset = pr.value((slip or pr.slips[0]).onset, P)
        if not et.free:
            T = pr.value(et.value, P)
        else:
            T = et.guess if start_time is None else start_time
        return self.transcription.collocation_times() * T <= onset

    def at(self, P, start_time: float | None = None) -> dict:
        """The bounds at the numeric ``P``; the onset window on ``start_time`` (the
        start's end time, :meth:`columns_in_onset`)."""
        pr, sc, lay = self.problem, self.sc, self.layout
        nm, ncol = len(pr.states), lay.columns
        scales, time_scale = sc.numeric(P)
        rated = [pr.controls[i] for i in sc.rated]
        lo = np.array([pr.value(q.lower, P) for q in (*pr.states, *rated, *pr.algebraic)])
        hi = np.array([pr.value(q.upper, P) for q in (*pr.states, *rated, *pr.algebraic)])
        lo, hi = lo / scales, hi / scales
        z0_lo, z0_hi = lo.copy(), hi.copy()
        for i, s in enumerate(pr.states):
            if s.start is not None:
                z0_lo[i] = z0_hi[i] = pr.value(s.start, P) / scales[i]
        for k, i in enumerate(sc.rated):
            c = pr.controls[i]
            if c.start is not None:
                z0_lo[nm + k] = z0_hi[nm + k] = pr.value(c.start, P) / scales[nm + k]
        Zlo, Zhi = np.repeat(lo[:, None], ncol, 1), np.repeat(hi[:, None], ncol, 1)
        for i, s in enumerate(pr.states):
            if s.end is not None:
                Zlo[i, -1] = Zhi[i, -1] = pr.value(s.end, P) / scales[i]
        for slip, w in zip(sc.slips, sc.wheels, strict=True):
            self._slip(slip, w, P, scales, start_time, z0_lo, z0_hi, Zlo, Zhi)
        cs = sc.numeric_controls(P)
        ulo = np.array(
            [-1.0 if c.rate else pr.value(c.lower, P) / cs[i] for i, c in enumerate(pr.controls)]
        )
        uhi = np.array(
            [1.0 if c.rate else pr.value(c.upper, P) / cs[i] for i, c in enumerate(pr.controls)]
        )
        Ulo, Uhi = np.repeat(ulo[:, None], lay.nodes, 1), np.repeat(uhi[:, None], lay.nodes, 1)
        et = pr.end_time
        T_lo = T_hi = None
        placed = self.transcription.is_placed
        if placed:  # free durations; the mesh state at its points; the end time a row
            m, pts = pr.index(self.transcription.mesh_state), self.transcription.mesh_points
            z0_lo[m] = z0_hi[m] = pts[0] / scales[m]
            ends = np.arange(lay.degree - 1, ncol, lay.degree)
            Zlo[m, ends] = Zhi[m, ends] = np.asarray(pts[1:]) / scales[m]
            pace = self.transcription.pace or (0.0, np.inf)
            T_lo = np.full(lay.nodes, pace[0] / time_scale)
            T_hi = np.full(lay.nodes, pace[1] / time_scale)
        elif et.free:
            T_lo = np.r_[pr.value(et.lower, P) / time_scale, np.full(lay.nodes - 1, -np.inf)]
            T_hi = np.r_[pr.value(et.upper, P) / time_scale, np.full(lay.nodes - 1, np.inf)]
        ubg = self.ubg.copy()
        bounded = {
            _named("slip bound", label): slip
            for label, slip in pr.slip_labels()
            if not slip.variable and slip.margin is not None
        }
        at = self.lbg.size - self.rows.lower().size
        lbg = self.lbg.copy()
        for name, lo, _ in self.rows.blocks:
            if name == "end time" and placed:
                lbg[at] = pr.value(et.lower, P) / time_scale
                ubg[at] = pr.value(et.upper, P) / time_scale
            if name in bounded:
                onset = self.columns_in_onset(P, start_time, bounded[name])
                ubg[at : at + lo.size][onset[path_columns(pr, lay)]] = np.inf
            at += lo.size
        return {
            "lbx": lay.join(z0_lo, Zlo, Ulo, T_lo),
            "ubx": lay.join(z0_hi, Zhi, Uhi, T_hi),
            "lbg": lbg,
            "ubg": ubg,
        }

    def _slip(self, slip, w, P, scales, start_time, z0_lo, z0_hi, Zlo, Zhi) -> None:
        """The bounds of the slip variable in row ``w``: wide in the onset window, then
        the slip bound; its start and end values from the wheel's and the speed's."""
        pr = self.problem
        sv = {k: float(v) for k, v in slip.values(pr.parameters, ca.DM(P)).items()}
        scale = scales[w]
        wide = slip.sigma_max / sv["hx"] / scale
        lo_free = -np.inf if slip.forward else -wide
        if slip.locked_speed is not None:  # within the slip of a wheel locked at that speed
            lo_free = max(lo_free, -pr.value(slip.locked_speed, P) / sv["vN"] / scale)
        Zlo[w, :], Zhi[w, :] = lo_free, wide
        if slip.margin is not None:
            tight = (1.0 - slip.margin) * sv["sM"] / sv["hx"] / scale
            after = ~self.columns_in_onset(P, start_time, slip)
            Zlo[w, after], Zhi[w, after] = -tight, tight
            if slip.locked_speed is not None:
                Zlo[w, after] = np.maximum(Zlo[w, after], lo_free)
        z0_lo[w], z0_hi[w] = (0.0, 0.0) if slip.rolling_start else (lo_free, wide)
        for which, lo, hi, col in (("start", z0_lo, z0_hi, None), ("end", Zlo, Zhi, -1)):
            wheel_value = getattr(pr.states[w], which)
            if wheel_value is None:
                continue
            speed = self._fixed_speed(slip, which, P)
            wheel_value = pr.value(wheel_value, P)
            sigma = slip_variable(speed, wheel_value, sv["r"], sv["vN"], sv["hx"]) / scale
            if col is None:
                lo[w] = hi[w] = sigma
            else:
                lo[w, col] = hi[w, col] = sigma

    def _fixed_speed(self, slip, which: str, P) -> float:
        """v of ``slip`` at the start or the end (``which``), from the fixed values of
        the states it depends on (the problem checked that they are fixed)."""
        pr = self.problem
        names = tuple(s.name for s in pr.states)
        x = np.zeros(len(pr.states))
        for i in speed_states(slip, names, len(pr.parameters)):
            x[i] = pr.value(getattr(pr.states[i], which), P)
        return float(speed_value(slip, names, ca.DM(x), ca.DM(np.asarray(P, dtype=float))))

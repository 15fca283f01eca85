"""Radau IIA collocation of a core problem, with per-interval time copies.

Its pieces serve the structured NLPs of the braking problems and the lane
change too: the graded :func:`mesh`, the :func:`collocation_times` on it and
the residuals of one interval, :func:`radau_interval` (their layout is
:class:`ocp.core.structured.Layout`).  The scheme is the one of the braking
OCP (:mod:`ocp.problems.braking.transcription`, whose docstring gives the
reasons): Radau IIA of degree d (3 by default) is
L-stable, so the stiff wheel-tire mode (~116 rad/s for the paper's car) is
damped rather than resolved, and stiffly accurate, so the end of each
interval is its last collocation point and no continuity variable is
needed.  Time is t = T*tau, tau in [0, 1]; with a free end time each
interval k carries its own copy T_k, chained by T_{k+1} = T_k, so that no
column of the constraint Jacobian is dense and the KKT matrix stays banded
(with a fixed end time T is a number).  A mesh placed in a state
(:meth:`Transcription.placed`, X along a course) drops the chain: each
T_k is free, interval k lasts T_k*dtau_k (dtau_k its share of the state's
run), the end time is their sum (one constraint row within the end time's
bounds), and the state is fixed at each interval's end by a bound, so the
nodes sit at known values of it.  Controls are constant on each
interval; a rate-limited control is a state whose rate is the NLP's
control.

Variables (all scaled: x/scale, u/scale, T/time_scale)::

    w = (z0, Z, U, T_0 ... T_{N-1})     z0: ns, Z: ns x d*N, U: nu x N

where the states are the model's (the wheel speed replaced by the slip
variable sigma with :class:`ocp.core.slip.SlipVariable`) followed by the
rate-limited controls.  Constraints g = (Radau residuals (divided by the
interval width, O(1)), the chain of the T_k (a placed mesh: the end
time), Omega >= 0 with a slip variable, path constraints at the
collocation points (a windowed one on its window's points), start and
end constraints).  The mesh in tau has widths proportional to
1/(1 + g0*exp(-tau/w0) + g1*exp(-(1 - tau)/w1)) (g0 = g1 = 0: uniform): a
launch or a brake onset, where the tire force builds up, gets intervals
1 + g0 times smaller, a stop (the wheel locking as v falls to 0) 1 + g1.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.checks import require_count, require_nonnegative, require_positive

from .problem import OptimalControlProblem
from .quantity import is_number, quantity
from .slip import slip_rate, speed_rate, speed_value, wheel_speed


@dataclass(frozen=True, slots=True, kw_only=True)
class Transcription:
    """How the problem becomes an NLP.

    Attributes
    ----------
    nodes : int
        Mesh intervals N (2 ... 5000).
    degree : int
        Radau IIA degree d (1 ... 9).
    grading, grading_width : float
        Refinement at the start: widths proportional to
        ``1/(1 + grading*exp(-tau/grading_width) + end)`` (tau the normalized
        time).
    end_grading, end_grading_width : float
        ``end = end_grading*exp(-(1 - tau)/end_grading_width)``: refinement
        at the end (a stop, where the wheel locks as the car comes to rest).
    mesh_state, mesh_points : str, tuple of float
        A mesh placed in a state (:meth:`placed`): the state's values at the
        N + 1 mesh points; each interval's duration is then free.  None: the
        mesh is in time.
    pace : (float, float) or None
        With a placed mesh: bounds [s] of each interval's pace (:meth:`placed`).
    """

    nodes: int = 50
    degree: int = 3
    grading: float = 0.0
    grading_width: float = 0.02
    end_grading: float = 0.0
    end_grading_width: float = 0.01
    mesh_state: str | None = None
    mesh_points: tuple[float, ...] | None = None
    pace: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        require_count("nodes", self.nodes, 2, 5000)
        require_count("degree", self.degree, 1, 9)
        require_nonnegative("grading", self.grading)
        require_positive("grading_width", self.grading_width)
        require_nonnegative("end_grading", self.end_grading)
        require_positive("end_grading_width", self.end_grading_width)
        if (self.mesh_state is None) != (self.mesh_points is None):
            given = "mesh_state" if self.mesh_points is None else "mesh_points"
            missing = "mesh_points" if self.mesh_points is None else "mesh_state"
            raise ParameterError(missing, None, f"a placed mesh needs it beside {given}")
        if self.mesh_state is None:
            if self.pace is not None:
                raise ParameterError("pace", self.pace, "needs a placed mesh (mesh_state)")
            return
        if self.pace is not None:
            try:
                lo, hi = (float(v) for v in self.pace)
            except (TypeError, ValueError):
                lo = hi = float("nan")
            if not 0 <= lo < hi:
                rule = "must be (lower, upper) [s] with 0 <= lower < upper"
                raise ParameterError("pace", self.pace, rule)
            object.__setattr__(self, "pace", (lo, hi))
        if not isinstance(self.mesh_state, str) or not self.mesh_state:
            raise ParameterError("mesh_state", self.mesh_state, "must be a state's name")
        points = np.asarray(self.mesh_points, dtype=float).ravel()
        if points.size < 3 or not np.all(np.isfinite(points)):
            raise ParameterError("mesh_points", self.mesh_points, "must be 3 or more numbers")
        if not np.all(np.diff(points) > 0):
            raise ParameterError("mesh_points", self.mesh_points, "must increase strictly")
        if self.nodes != points.size - 1:
            rule = f"must be len(mesh_points) - 1 = {points.size - 1} (Transcription.placed)"
            raise ParameterError("nodes", self.nodes, rule)
        if self.grading or self.end_grading:
            rule = "must be 0 with a placed mesh (its points are the mesh)"
            raise ParameterError("grading" if self.grading else "end_grading", 1, rule)
        object.__setattr__(self, "mesh_points", tuple(float(x) for x in points))

    @classmethod
    def placed(cls, state: str, points, degree: int = 3, pace=None) -> Transcription:
        """A mesh placed in ``state``: the state's value at the mesh point k is
        ``points[k]`` (N + 1 strictly increasing numbers, in its unit).

        The state must be monotone along the answer (a distance along a
        course, X of a car driving forward): the nodes sit at known values
        of it, each interval has a free duration of its own (no chain), and
        a path constraint may hold on a window of it
        (:class:`ocp.core.problem.Constraint`'s ``window``).  The end time is
        free.  ``pace = (lower, upper)`` [s] bounds each interval's pace, the end
        time the whole run would take at that interval's pace (its duration over its
        share of the run; default none but >= 0).
        """
        pts = tuple(np.asarray(points, dtype=float).ravel())
        return cls(nodes=max(len(pts) - 1, 2), degree=degree, mesh_state=state, mesh_points=pts,
                   pace=pace)  # fmt: skip

    @property
    def is_placed(self) -> bool:
        """Whether the mesh is placed in a state (:meth:`placed`)."""
        return self.mesh_state is not None

    def mesh(self) -> np.ndarray:
        """Mesh points 0 = tau_0 < ... < tau_N = 1 (:func:`mesh`, its last point exactly 1).

        With a placed mesh, the mesh points' fractions of the state's range: interval k's
        share dtau_k of tau is its share of the state's run (its duration is its own)."""
        if self.is_placed:
            pts = np.asarray(self.mesh_points)
            tau = (pts - pts[0]) / (pts[-1] - pts[0])
            tau[-1] = 1.0
            return tau
        widths = (self.grading_width, self.end_grading_width)
        tau = mesh(self.nodes, (self.grading, self.end_grading), widths)
        tau[-1] = 1.0  # exactly (the sum's rounding)
        return tau

    def collocation_times(self) -> np.ndarray:
        """tau of the d*N collocation points, interval by interval."""
        return collocation_times(self.mesh(), self.degree)


#: Default widths of the mesh refinement at the start (a launch, a brake onset) and at
#: the end (a stop), in normalized time.
ONSET_WIDTH, STOP_WIDTH = 0.02, 0.01


def mesh(nodes: int, grading: tuple[float, float], widths=(ONSET_WIDTH, STOP_WIDTH)) -> np.ndarray:
    """Mesh points 0 = tau_0 < ... < tau_N (= 1 up to the sum's rounding) in normalized time.

    Interval widths are proportional to
    1/(1 + g0*exp(-tau/w0) + g1*exp(-(1 - tau)/w1)) at the interval's
    midpoint tau, with ``grading = (g0, g1)`` and ``widths = (w0, w1)``
    (the midpoints refined five times).  The structured NLPs of the braking
    problems and the lane change take these points as they are;
    :meth:`Transcription.mesh` sets the last one to exactly 1.
    """
    g0, g1 = grading
    w0, w1 = widths
    u = (np.arange(nodes) + 0.5) / nodes
    for _ in range(5):  # widths evaluated at the (refined) interval midpoints
        w = 1.0 / (1.0 + g0 * np.exp(-u / w0) + g1 * np.exp(-(1 - u) / w1))
        tau = np.concatenate([[0.0], np.cumsum(w) / np.sum(w)])
        u = 0.5 * (tau[1:] + tau[:-1])
    return tau


def collocation_times(tau: np.ndarray, degree: int) -> np.ndarray:
    """Normalized times of the d Radau points of each interval of the mesh ``tau``, in order."""
    c = np.array(ca.collocation_points(degree, "radau"))
    return (tau[:-1, None] + np.diff(tau)[:, None] * c[None, :]).ravel()


@dataclass(frozen=True, slots=True)
class Layout:
    """Positions in w = (z0, Z, U, T_0..T_{N-1}) (T only with a free end time)."""

    nodes: int
    degree: int
    states: int
    controls: int
    free_time: bool

    @property
    def columns(self) -> int:
        return self.degree * self.nodes

    @property
    def size(self) -> int:
        ns, nu, N = self.states, self.controls, self.nodes
        return ns + ns * self.columns + nu * N + (N if self.free_time else 0)

    def split(self, w):
        """(z0, Z, U, T) of ``w`` (T a 1 x N row, or None with a fixed end time)."""
        ns, nu, N = self.states, self.controls, self.nodes
        nz = ns * self.columns
        z0 = w[:ns]
        Z = ca.reshape(w[ns : ns + nz], ns, self.columns)
        U = ca.reshape(w[ns + nz : ns + nz + nu * N], nu, N)
        T = ca.reshape(w[ns + nz + nu * N :], 1, N) if self.free_time else None
        return z0, Z, U, T

    def join(self, z0, Z, U, T=None) -> np.ndarray:
        """Inverse of :meth:`split` for numbers (T one value or N values)."""
        parts = [np.ravel(z0), np.ravel(Z, order="F"), np.ravel(U, order="F")]
        if self.free_time:
            parts.append(np.broadcast_to(np.ravel(np.asarray(T, dtype=float)), (self.nodes,)))
        return np.concatenate(parts)


@dataclass(frozen=True, slots=True)
class Scaled:
    """The transcribed states: scales, names, and the map back to the model's x.

    The transcribed state is (the model's states, the slip variable sigma in
    place of the wheel's speed; the values of rate-limited controls; the
    algebraic states), in this order: the algebraic rows last, as
    :func:`radau_interval` wants them.

    ``scales`` and ``time_scale`` are the numbers at the problem's default values;
    a scale given as a name or a Function of p (:mod:`ocp.core.quantity`) enters
    the NLP as an expression of p (:meth:`state_scales`, :meth:`time_scale_at`):
    so does the slip variable's, sM/hx, where hx or sM is one.
    """

    problem: OptimalControlProblem
    scales: np.ndarray  # of the transcribed states, at the default values
    names: tuple[str, ...]
    wheels: tuple[int, ...]  # the wheel states that are slip variables sigma in the NLP
    slips: tuple  # their SlipVariables, in the same order
    rated: tuple[int, ...]  # controls that are states
    control_scales: np.ndarray  # of the NLP's controls (rates for rated ones)
    time_scale: float
    algebraic: int = 0  # the number of algebraic states (the last rows)

    @classmethod
    def of(cls, problem: OptimalControlProblem) -> Scaled:
        P0 = problem.values
        scales = [problem.value(s.scale, P0) for s in problem.states]
        names = [s.name for s in problem.states]
        slips = tuple(s for s in problem.slips if s.variable)
        wheels = tuple(problem.index(s.wheel) for s in slips)
        for slip, wheel in zip(slips, wheels, strict=True):
            sv = slip.values(problem.parameters, ca.DM(problem.values))
            scales[wheel] = float(sv["sM"] / sv["hx"])
            names[wheel] = "sigma" if len(slips) == 1 else f"sigma_{slip.wheel}"
        rated = tuple(i for i, c in enumerate(problem.controls) if c.rate is not None)
        pars, p0 = problem.parameters, ca.DM(problem.values)
        for i in rated:
            scales.append(float(problem.controls[i].scale_at(pars, p0)))
            names.append(problem.controls[i].name)
        for z in problem.algebraic:
            scales.append(problem.value(z.scale, P0))
            names.append(z.name)
        cs = [
            problem.value(c.rate, P0) if c.rate is not None else float(c.scale_at(pars, p0))
            for c in problem.controls
        ]
        return cls(
            problem,
            np.array(scales),
            tuple(names),
            wheels,
            slips,
            rated,
            np.array(cs),
            problem.value(problem.end_time.time_scale, P0),
            len(problem.algebraic),
        )

    def state_scale(self, i: int, p):
        """The scale of transcribed state ``i`` at p: the number (of :attr:`scales`) where
        it does not follow p, else an expression of ``p``."""
        pr = self.problem
        if i >= len(pr.states) + len(self.rated):  # an algebraic state
            q = pr.algebraic[i - len(pr.states) - len(self.rated)].scale
            return self.scales[i] if is_number(q) else quantity(q, pr.parameters, p)
        if i >= len(pr.states):  # a rate-limited control's value
            c = pr.controls[self.rated[i - len(pr.states)]]
            return c.scale_at(pr.parameters, p) if c.follows else self.scales[i]
        if i in self.wheels:  # the slip variable's, sM/hx
            slip = self.slips[self.wheels.index(i)]
            if not slip.follows:
                return self.scales[i]
            sv = slip.values(pr.parameters, p)
            return sv["sM"] / sv["hx"]
        q = pr.states[i].scale
        return self.scales[i] if is_number(q) else quantity(q, pr.parameters, p)

    def control_scale(self, i: int, p):
        """The scale of the NLP's control ``i`` at p (a rate-limited control's: its rate):
        the number where it does not follow p, else an expression of ``p``."""
        c, pars = self.problem.controls[i], self.problem.parameters
        if c.rate is not None:
            return self.control_scales[i] if is_number(c.rate) else quantity(c.rate, pars, p)
        return c.scale_at(pars, p) if c.follows else self.control_scales[i]

    def numeric_controls(self, P) -> np.ndarray:
        """The NLP's control scales at the numeric parameters ``P``."""
        P = ca.DM(np.asarray(P, dtype=float))
        n = len(self.problem.controls)
        return np.array([float(self.control_scale(i, P)) for i in range(n)])

    def state_scales(self, p):
        """All the transcribed states' scales at p (a DM where none follows p)."""
        scales = [self.state_scale(i, p) for i in range(len(self.scales))]
        return ca.DM(self.scales) if all(map(is_number, scales)) else ca.vertcat(*scales)

    def time_scale_at(self, p):
        """The NLP's unit of time at p (the number where it does not follow p)."""
        q = self.problem.end_time.time_scale
        return self.time_scale if is_number(q) else quantity(q, self.problem.parameters, p)

    def numeric(self, P) -> tuple[np.ndarray, float]:
        """(state scales, time scale) at the numeric parameters ``P``."""
        P = ca.DM(np.asarray(P, dtype=float))
        return np.array(ca.DM(self.state_scales(P))).ravel(), float(self.time_scale_at(P))

    def physical(self, z, u, p):
        """(x, u) in the model's units from scaled columns z and NLP controls u."""
        nm = len(self.problem.states)
        x = z[:nm] * self.state_scales(p)[:nm]
        if self.wheels:  # every v first (no v depends on a wheel row), then the Omegas
            names = tuple(s.name for s in self.problem.states)
            rows = [x[i] for i in range(nm)]
            for slip, w in zip(self.slips, self.wheels, strict=True):
                sv = slip.values(self.problem.parameters, p)
                v = speed_value(slip, names, x, p)
                rows[w] = wheel_speed(v, x[w], sv["r"], sv["vN"], sv["hx"])
            x = ca.vertcat(*rows)
        uu = [u[i] * self.control_scale(i, p) for i in range(len(self.problem.controls))]
        for k, i in enumerate(self.rated):
            uu[i] = z[nm + k] * self.state_scale(nm + k, p)
        return x, ca.vertcat(*uu)

    def algebraic_values(self, z, p):
        """The algebraic states in the model's units from scaled columns z (empty if none)."""
        first = len(self.scales) - self.algebraic
        if not self.algebraic:
            return z[first:]
        scales = ca.vertcat(*[self.state_scale(i, p) for i in range(first, len(self.scales))])
        return z[first:] * scales

    def rhs(self) -> ca.Function:
        """``(z, u, P) -> dz/dt_s`` (per time_scale, in state scales), SX; the algebraic
        rows (the last) are the model's residuals over the algebraic states' scales."""
        pr = self.problem
        ns, nu, npar = len(self.scales), len(pr.controls), len(pr.parameters)
        z, u, p = ca.SX.sym("z", ns), ca.SX.sym("u", nu), ca.SX.sym("p", npar)
        x, uu = self.physical(z, u, p)
        if self.algebraic:
            out = pr.model(x, self.algebraic_values(z, p), uu, p)
            xdot, alg = out[0], out[1]
        else:
            xdot = pr.model(x, uu, p)
            xdot = xdot[0] if isinstance(xdot, (list, tuple)) else xdot
        rates = [xdot[i] for i in range(len(pr.states))]
        names = tuple(s.name for s in pr.states)
        for slip, w in zip(self.slips, self.wheels, strict=True):
            sv = slip.values(pr.parameters, p)
            v, dv = speed_value(slip, names, x, p), speed_rate(slip, names, x, xdot, p)
            rates[w] = slip_rate(v, x[w], dv, xdot[w], sv["r"], sv["vN"], sv["hx"])
        rates += [u[i] * self.control_scale(i, p) for i in self.rated]
        scales = self.state_scales(p)
        nd = ns - self.algebraic
        dz = self.time_scale_at(p) * ca.vertcat(*rates) / scales[:nd]
        if self.algebraic:
            dz = ca.vertcat(dz, alg / scales[nd:])
        return ca.Function("scaled_rhs", [z, u, p], [dz], ["z", "u", "P"], ["dz"])


def radau_interval(rhs: ca.Function, degree: int, algebraic: int = 0) -> ca.Function:
    """Radau residuals of one interval of a scaled model ``rhs``: ``(z, u, P) -> dz``.

    Returns ``(zs, Z, u, T, dtau, P) -> res`` (ns x d): ``zs`` the scaled
    state at the interval's start, ``Z`` at its collocation points, ``T``
    the (scaled) end time; ``res = (Lagrange derivative at the points)/dtau
    - T*rhs(Z, u, P)``.  The last ``algebraic`` rows of z are algebraic
    variables (an index-1 DAE): ``rhs`` returns their residuals there, which
    must vanish at the collocation points (the start's value of them is not
    used).
    """
    ns, nu = rhs.size1_in(0), rhs.size1_in(1)
    C, _, _ = ca.collocation_coeff(ca.collocation_points(degree, "radau"))
    zs, Z = ca.SX.sym("zs", ns), ca.SX.sym("Z", ns, degree)
    u, T, dtau = ca.SX.sym("u", nu), ca.SX.sym("T"), ca.SX.sym("dtau")
    P = ca.SX.sym("P", rhs.size1_in(2))
    f = rhs.map(degree)(Z, u, P)
    nd = ns - algebraic
    slopes = ca.horzcat(zs[:nd], Z[:nd, :]) @ ca.DM(C)
    res = ca.vertcat(slopes / dtau - T * f[:nd, :], f[nd:, :])
    return ca.Function(
        "radau_interval",
        [zs, Z, u, T, dtau, P],
        [res],
        ["zs", "Z", "u", "T", "dtau", "P"],
        ["res"],
    )


def quadrature_weights(degree: int) -> np.ndarray:
    """Radau quadrature weights of the d points over a unit interval."""
    return np.array(ca.collocation_coeff(ca.collocation_points(degree, "radau"))[2]).ravel()


def _expand(lower, upper, n: int, name: str) -> tuple[np.ndarray, np.ndarray]:
    lo = np.broadcast_to(np.asarray(lower, dtype=float), (n,)).copy()
    hi = np.broadcast_to(np.asarray(upper, dtype=float), (n,)).copy()
    if np.any(lo > hi):
        raise ParameterError(f"{name}.lower", lower, f"must be <= upper = {upper!r}")
    return lo, hi

"""Options of IPOPT and of the NLP's derivatives: :class:`SolverOptions`, a frozen object.

And the structured NLPs' transcription options, :class:`TranscriptionOptions`.

Everything of the solver that changes the NLP's *structure* lives here: a
solver is built once per (problem structure, transcription, SolverOptions)
and re-solved for any values.  The core's :class:`ocp.core.CoreSolver` takes
these options, and so do the problems that solve their own NLP (the braking
problems, whose transcription options are :class:`TranscriptionOptions`,
here too, with :data:`MAX_NODES`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from tmeasy_sym.codegen.compiler import check_jit
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.checks import require_nonnegative, require_positive

#: How IPOPT gets the NLP's derivatives (:class:`SolverOptions`).
DERIVATIVES = ("structured", "expanded")
#: How the structured derivatives are mapped over the intervals.
MAP_MODES = ("serial", "unroll")
DERIVATIVE_TESTS = ("none", "first-order", "second-order", "only-second-order")


def _int_at_least(name: str, value: object, low: int, high: int | None = None) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ParameterError(name, value, f"must be an integer >= {low}")
    if high is not None and value > high:
        raise ParameterError(name, value, f"must be an integer in [{low}, {high}]")


def _positive(name: str, value: object, *, zero_ok: bool = False) -> None:
    (require_nonnegative if zero_ok else require_positive)(name, value)


@dataclass(frozen=True, slots=True, kw_only=True)
class SolverOptions:
    """IPOPT settings and failure handling.

    Attributes
    ----------
    tol : float
        IPOPT's ``tol`` on the scaled NLP.
    max_iter : int
        Iteration limit (0 runs only the derivative checker, if asked).
    mu_init : float
        IPOPT's initial barrier parameter.  The guess is nearly feasible and
        close to the optimum; IPOPT's default 0.1 pushes the iterates far
        from it first (measured on the 15-case grid at N = 60: 2181
        iterations and 2 failures against 504 and none with 1e-5).  The
        default is 1e-6, with ``perturb_dec_fact`` 0.03: at 20 m/s on a flat
        road the iterations at N = 50, 100, 200, 400, 800 are 27, 30, 25, 26
        and 27, against 31, 37, 45, 37 and 44 with 1e-5 and IPOPT's 1/3
        (docs: ocp.md, Solver).
    perturb_dec_fact : float or None
        IPOPT's ``perturb_dec_fact``: how fast the Hessian's regularization
        falls after an iteration that needed it (IPOPT's default 1/3 where
        None).  The NLP is nonconvex in many iterations, and every iteration
        that starts from too large a regularization costs an extra
        factorization; 0.03 lets it go sooner once it is no longer needed.
        At 20 m/s, N = 800: 27 iterations against 32 with 0.1 and 33 with
        0.05; at 10 m/s, N = 800: 48 against 65 with 0.1 (docs: ocp.md,
        Solver).
    print_level : int
        IPOPT's print level, 0 (silent) to 12.
    derivative_test : str
        IPOPT's ``derivative_test``: "none", "first-order", "second-order" or
        "only-second-order".
    output_file : str or None
        IPOPT writes its log there (at ``file_print_level`` 5) if given.
    throw : bool
        Raise :class:`~tmeasy_sym.errors.SolverError` when IPOPT fails
        (default); with False a result with ``success=False`` is returned.
    mumps_pivot_order : int
        MUMPS's fill-reducing ordering (ICNTL(7)).  The NLP is banded (the
        per-interval time copies chain the intervals), and approximate
        minimum degree (0) orders it best of the eight: IPOPT time at
        20 m/s, N = 100 / 800, best of 3, 0.107 / 1.377 s with 0, 0.123 /
        1.506 s with approximate minimum fill (2, the default before),
        0.129 / 1.601 s with MUMPS's automatic choice (7); 6 (QAMD) ties with 0.
    mumps_mem_percent : int
        MUMPS's workspace margin over its estimate, in percent (ICNTL(14)).
        IPOPT's default, 1000, makes MUMPS allocate and clear eleven times
        the estimate at every factorization; past a few MB that memory comes
        fresh from the kernel each time, and its page faults made the cost
        per iteration grow faster than N.  20 (default): N = 400 / 800 over
        N = 100 3.9 / 11.0 against 5.0 / 12.3 with 1000 (with ordering 0
        and 2 respectively; docs: ocp.md, Solver).  Where the margin is too
        small IPOPT raises it and factorizes again.
    blas_threads : int or None
        Threads of CasADi's bundled OpenBLAS, which MUMPS calls
        (:mod:`ocp.core.blas`): set once per process when a solver is built.
        1 (default) gives the same wall time as 2 at a third less CPU time;
        None leaves the library's own setting.
    derivatives : str
        How IPOPT gets the constraint Jacobian and the Hessian of the
        Lagrangian: "structured" (default) differentiates one collocation
        interval and maps it over the N intervals (:mod:`ocp.core.structured`);
        "expanded" is CasADi's own, on the whole NLP expanded to one SX graph
        (the path before; its cost per call grows faster than N inside IPOPT,
        and its build takes seconds).  Measured at 20 m/s: equal solve times
        up to N = 100, 1.1 to 1.2 times faster structured at N = 200 and 800,
        builds 6 to 48 times shorter (docs: ocp.md, Derivatives).
    map_mode : str
        How the structured derivatives run over the intervals: "serial"
        (default) or "unroll" (CasADi's ``Function.map``).
    jit : bool or "auto"
        Compile the structured derivatives' interval Functions to C (-O2)
        and load them with ``casadi.external``: True (a C compiler is
        needed), False, or "auto" (default: where a C compiler is found).
        The library is compiled once per tire structure, rate limit and
        degree, about 1 s, into the kernel cache folder
        (``$TMEASY_KERNEL_CACHE``, default ``~/.cache/tmeasy-sym/kernels``),
        where later processes find it; then the Hessian costs 6 to 8 times
        and the Jacobian 2 to 3.5 times less per call, and the solve at
        N = 100 about 0.8 times as long.
    jit_constraints : bool
        Where ``jit`` compiles the interval Functions and the NLP is not
        expanded, evaluate the constraints g (IPOPT's callback at every trial
        point) through the compiled interval residual too (default True; the
        same values bit for bit; :func:`ocp.core.solve.nlp_and_options`).  At
        N = 100, 20 m/s, g took 34 of the 48 ms of callbacks in CasADi's VM, 6 ms
        compiled (``python benchmarks/bench_constraints.py``).
    expand : bool
        With "structured": expand the NLP's own functions (f, g) to SX too.
    ipopt : tuple of (name, value)
        Further IPOPT options.
    """

    tol: float = 1e-8
    max_iter: int = 500
    mu_init: float = 1e-6
    perturb_dec_fact: float | None = 0.03
    print_level: int = 0
    derivative_test: str = "none"
    output_file: str | None = None
    throw: bool = True
    mumps_pivot_order: int = 0
    mumps_mem_percent: int = 20
    blas_threads: int | None = 1
    derivatives: str = "structured"
    map_mode: str = "serial"
    jit: bool | str = "auto"
    jit_constraints: bool = True
    expand: bool = False
    ipopt: tuple[tuple[str, object], ...] = field(default=())

    def __post_init__(self) -> None:
        _positive("tol", self.tol)
        _int_at_least("max_iter", self.max_iter, 0)
        _positive("mu_init", self.mu_init)
        if self.perturb_dec_fact is not None and not (
            isinstance(self.perturb_dec_fact, (int, float))
            and not isinstance(self.perturb_dec_fact, bool)
            and 0 < self.perturb_dec_fact < 1
        ):
            raise ParameterError(
                "perturb_dec_fact", self.perturb_dec_fact, "must be a number in (0, 1) or None"
            )
        _int_at_least("print_level", self.print_level, 0)
        if self.mumps_pivot_order not in range(8):
            raise ParameterError(
                "mumps_pivot_order", self.mumps_pivot_order, "must be an integer from 0 to 7"
            )
        _int_at_least("mumps_mem_percent", self.mumps_mem_percent, 0)
        if self.blas_threads is not None:
            _int_at_least("blas_threads", self.blas_threads, 1)
        if self.derivative_test not in DERIVATIVE_TESTS:
            raise ParameterError(
                "derivative_test",
                self.derivative_test,
                f"must be one of {', '.join(DERIVATIVE_TESTS)}",
            )
        if self.derivatives not in DERIVATIVES:
            raise ParameterError(
                "derivatives", self.derivatives, f"must be one of {', '.join(DERIVATIVES)}"
            )
        if self.map_mode not in MAP_MODES:
            rule = f"must be one of {', '.join(MAP_MODES)}"
            raise ParameterError("map_mode", self.map_mode, rule)
        for name in ("expand", "jit_constraints"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(name, getattr(self, name), "must be True or False")
        check_jit(self.jit)
        for item in self.ipopt:
            if not (isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], str)):
                raise ParameterError("ipopt", item, "entries must be (name, value) pairs")

    def ipopt_options(self) -> dict[str, object]:
        """The options dict handed to IPOPT."""
        opts: dict[str, object] = {
            "tol": self.tol,
            "max_iter": self.max_iter,
            "mu_init": self.mu_init,
            "print_level": self.print_level,
            "derivative_test": self.derivative_test,
            "mumps_pivot_order": self.mumps_pivot_order,
            "mumps_mem_percent": self.mumps_mem_percent,
            "sb": "yes",
        }
        if self.perturb_dec_fact is not None:
            opts["perturb_dec_fact"] = self.perturb_dec_fact
        if self.output_file is not None:
            opts["output_file"] = self.output_file
            opts["file_print_level"] = 5
        opts.update(dict(self.ipopt))
        return opts

    def structure(self) -> tuple:
        """What the solver object depends on (everything but ``throw``)."""
        return (
            self.tol,
            self.max_iter,
            self.mu_init,
            self.perturb_dec_fact,
            self.print_level,
            self.derivative_test,
            self.output_file,
            self.mumps_pivot_order,
            self.mumps_mem_percent,
            self.blas_threads,
            self.derivatives,
            self.map_mode,
            self.jit,
            self.jit_constraints,
            self.expand,
            self.ipopt,
        )


#: Initial guesses of the braking problems (:func:`ocp.problems.braking.guess.initial_guess`).
GUESSES = ("slip_controller", "linear")

#: Most mesh intervals of a transcription (the NLP grows with N; 100 times the
#: usual 80, and the refinement doubles N only a few times).
MAX_NODES = 10_000


@dataclass(frozen=True, slots=True, kw_only=True)
class TranscriptionOptions:
    """How a structured Radau NLP is built: the braking problems' transcription.

    The quarter car's (:mod:`ocp.problems.braking.transcription`) and the
    two-track stop's; the mesh is :func:`ocp.core.transcription.mesh`.

    Attributes
    ----------
    nodes : int
        Number N of mesh intervals, in [4, :data:`MAX_NODES`].
    degree : int
        Collocation points per interval (Radau IIA), 1 to 5.
    grading : float
        Mesh refinement g0 >= 0 at the brake onset: intervals up to 1 + g0
        times smaller there (:func:`ocp.core.transcription.mesh`); 0 is uniform.
    end_grading : float
        Mesh refinement g1 >= 0 at the stop, likewise.
    control_penalty : float
        Weight w >= 0 of w * sum((u[k+1] - u[k])^2) in the objective, u the
        control in units of its bound (TBmax, or the rate): it damps the
        chattering a singular arc invites.  Measured at N = 60: it lengthens
        the stop by at most 3e-5 relative; the 15-case grid takes 504
        iterations with the default 1e-4, 525 with 0.
    guess : str
        Initial guess: "slip_controller" (default) or "linear" (see
        :mod:`ocp.problems.braking.guess`); it does not change the NLP.
    """

    nodes: int = 60
    degree: int = 3
    grading: float = 10.0
    end_grading: float = 3.0
    control_penalty: float = 1e-4
    guess: str = "slip_controller"

    def __post_init__(self) -> None:
        _int_at_least("nodes", self.nodes, 4, MAX_NODES)
        _int_at_least("degree", self.degree, 1)
        if self.degree > 5:
            raise ParameterError("degree", self.degree, "must be <= 5")
        _positive("grading", self.grading, zero_ok=True)
        _positive("end_grading", self.end_grading, zero_ok=True)
        _positive("control_penalty", self.control_penalty, zero_ok=True)
        if self.guess not in GUESSES:
            raise ParameterError("guess", self.guess, f"must be one of {', '.join(GUESSES)}")

    @property
    def mesh_grading(self) -> tuple[float, float]:
        """(onset, stop) refinement of the mesh."""
        return (self.grading, self.end_grading)

    def structure(self) -> tuple:
        """What the NLP depends on (everything but the guess; the road is the solver's own)."""
        return (self.nodes, self.degree, self.mesh_grading, self.control_penalty)

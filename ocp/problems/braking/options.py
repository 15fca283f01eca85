"""Options of the braking OCP's transcription: :class:`TranscriptionOptions`, a frozen object.

The problem itself (v0, slope, TBmax, rate limit) is
:class:`~.problem.BrakingProblem`; tire and car are tmeasy_sym's parameter
sets; the solver's options are :class:`ocp.core.options.SolverOptions`.
Everything that changes the NLP's *structure* lives in these two (and in the
tire's structure, the rate limit's presence): a solver is built once per
(tire structure, rate limit on/off, TranscriptionOptions, SolverOptions) and
re-solved for any values.
"""

from __future__ import annotations

from dataclasses import dataclass

from tmeasy_sym.errors import ParameterError

from ...core.options import _int_at_least, _positive

#: Initial guesses :func:`~.guess.initial_guess` can make.
GUESSES = ("slip_controller", "linear")

#: Most mesh intervals of a transcription (the NLP grows with N; 100 times the
#: usual 80, and the refinement doubles N only a few times).
MAX_NODES = 10_000


@dataclass(frozen=True, slots=True, kw_only=True)
class TranscriptionOptions:
    """How the OCP becomes an NLP (see :mod:`.transcription`).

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
        :mod:`.guess`); it does not change the NLP.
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

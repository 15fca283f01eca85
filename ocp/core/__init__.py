"""The problem-agnostic optimal control core: describe, transcribe, solve.

Describe a problem with :class:`OptimalControlProblem` (:class:`State`,
:class:`Control`, :class:`Constraint`, :class:`EndTime`, :class:`Cost`, the
stand-still :class:`SlipVariable`, one per wheel, its speed a state or a
Function of x and p; algebraic states for a DAE model), make its model from
any named CasADi Function with :func:`model_function`, transcribe it (Radau
IIA, :class:`Transcription`: its mesh in time, or placed in a state such as
X along a course, with path constraints on windows of it) and solve it with
:class:`CoreSolver` (IPOPT, MUMPS) from a :class:`Guess`.  A scale, a bound,
a start or end value and the end time may be a number, a parameter's name
or a Function of p (:mod:`ocp.core.quantity`).  Nothing here knows a
problem: the braking, the launch (:mod:`ocp.problems.launch`) or a lap are
users of it.
"""

from .model import model_function
from .options import SolverOptions
from .problem import Constraint, Control, Cost, EndTime, OptimalControlProblem, State
from .slip import SlipVariable, slip_rate, slip_variable, wheel_speed
from .solve import CoreSolver, Guess, OcpSolution, solve_ocp
from .transcription import Transcription

__all__ = [
    "Constraint",
    "Control",
    "CoreSolver",
    "Cost",
    "EndTime",
    "Guess",
    "OcpSolution",
    "OptimalControlProblem",
    "SlipVariable",
    "SolverOptions",
    "State",
    "Transcription",
    "model_function",
    "slip_rate",
    "slip_variable",
    "solve_ocp",
    "wheel_speed",
]

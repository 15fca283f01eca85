"""Exceptions of tmeasy-sym.

Every error raised for bad input names the field, the value and the rule it
breaks, so that the message alone tells the user what to change.
"""


class TMeasyError(Exception):
    """Base class of all errors raised by tmeasy-sym."""


class ParameterError(TMeasyError, ValueError):
    """A parameter value breaks a rule of the model.

    Parameters
    ----------
    field : str
        Name of the offending field (dotted path for nested parameters).
    value : object
        The value that was given.
    rule : str
        The rule the value breaks, in words.
    """

    def __init__(self, field: str, value: object, rule: str) -> None:
        self.field = field
        self.value = value
        self.rule = rule
        super().__init__(f"{field} = {value!r}: {rule}")


class ParameterFileError(TMeasyError, ValueError):
    """A parameter file cannot be read: unknown or missing keys, wrong types."""


class SimulationError(TMeasyError, RuntimeError):
    """A simulation cannot give its answer (the car did not stop, an event was not
    found, the integrator failed); the message says which."""


class IntegratorError(SimulationError):
    """The integrator (IDAS) failed; the message names the phase, SUNDIALS' reason
    and its return flag.  The command line exits with 3 on it, as on a failed
    optimization."""


class SolverError(TMeasyError, RuntimeError):
    """An optimization solver did not converge; the message holds its status.

    Parameters
    ----------
    message : str
    iterations : int
        The iterations the solver ran before it stopped (0 where not known).
    solve_time_s : float
        Its time [s] (0 where not known).
    """

    def __init__(self, message: str, *, iterations: int = 0, solve_time_s: float = 0.0) -> None:
        super().__init__(message)
        self.iterations = int(iterations)
        self.solve_time_s = float(solve_time_s)


class MissingExtraError(TMeasyError, ImportError):
    """An optional dependency is not installed; the message holds the install line.

    Parameters
    ----------
    module : str
        The module that cannot be imported (``SALib``, ``distributed``, ...).
    extra : str
        The extra of tmeasy-sym that installs it (``gsa``, ``pandas``).
    what : str
        What needs it, in words (``tmeasy gsa``, ``to_pandas()``).
    """

    def __init__(self, module: str, extra: str, what: str) -> None:
        self.module = module
        self.extra = extra
        super().__init__(
            f'{what} needs {module}, an optional dependency: pip install "tmeasy-sym[{extra}]"'
        )

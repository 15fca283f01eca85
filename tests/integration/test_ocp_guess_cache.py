"""The kind of guess is the caller's, not the cached solver's (a history-dependence bug).

The solver cache is keyed by the NLP's structure, which does not include the
kind of initial guess; a solver first built for ``guess="linear"`` used to
start every later default solve from the linear guess too, so the answer
depended on what had been solved before (1e-6 relative in a full-suite run).
"""

from ocp.core.options import TranscriptionOptions
from ocp.problems.braking.problem import BrakingProblem
from ocp.problems.braking.solve import solve_mesh
from tmeasy_sym.cache import clear_caches


def test_default_solve_is_the_same_after_a_linear_guess_built_the_solver(tire, car):
    problem = BrakingProblem(v0=20.0, slope_deg=-10.0)
    clear_caches()
    fresh = solve_mesh(problem, tire=tire, car=car)
    clear_caches()
    linear = solve_mesh(
        problem, tire=tire, car=car, transcription=TranscriptionOptions(guess="linear")
    )
    after = solve_mesh(problem, tire=tire, car=car)
    assert linear.stats["guess"] == "linear" and after.stats["guess"] == fresh.stats["guess"]
    assert after.stopping_distance_m == fresh.stopping_distance_m  # bitwise: same start
    assert after.iterations == fresh.iterations

"""The braking NLP's linear-algebra settings and the mesh refinement rule.

- SolverOptions: MUMPS's ordering and workspace margin reach IPOPT, bad values
  are refused with the field's name; the bundled OpenBLAS gets the thread count.
- ocp.problems.braking.robust.refined: N doubles; where the largest defect sits in the onset's
  layer the onset grading is refined too, up to its cap.
"""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from ocp.core import blas
from ocp.core.options import SolverOptions, TranscriptionOptions
from ocp.core.transcription import ONSET_WIDTH
from ocp.problems.braking.robust import MAX_ONSET_GRADING, ONSET_LAYERS, ONSET_REFINEMENT, refined
from ocp.verify.replay import MESH_TOLERANCE
from tmeasy_sym.errors import ParameterError


def test_the_defaults_reach_ipopt():
    opts = SolverOptions().ipopt_options()
    assert opts["mumps_pivot_order"] == 0
    assert opts["mumps_mem_percent"] == 20
    assert SolverOptions().blas_threads == 1


def test_the_barrier_defaults_reach_ipopt_and_none_leaves_ipopts_own():
    opts = SolverOptions().ipopt_options()
    assert opts["mu_init"] == 1e-6 and opts["perturb_dec_fact"] == 0.03
    assert "perturb_dec_fact" not in SolverOptions(perturb_dec_fact=None).ipopt_options()


def test_the_vehicle_keeps_the_barrier_its_figures_were_measured_with():
    from ocp.core.two_track import VEHICLE_PIVOT_ORDER, vehicle_solver_options

    opts = vehicle_solver_options().ipopt_options()
    assert opts["mu_init"] == 1e-5 and "perturb_dec_fact" not in opts
    assert opts["mumps_pivot_order"] == VEHICLE_PIVOT_ORDER
    assert vehicle_solver_options(mu_init=1e-7).mu_init == 1e-7  # the caller's value wins


def test_an_ipopt_option_given_by_name_wins():
    opts = SolverOptions(ipopt=(("mumps_mem_percent", 1000),)).ipopt_options()
    assert opts["mumps_mem_percent"] == 1000


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("mumps_mem_percent", -1),
        ("mumps_mem_percent", 2.5),
        ("mumps_mem_percent", True),
        ("blas_threads", 0),
        ("blas_threads", "1"),
        ("perturb_dec_fact", 0.0),
        ("perturb_dec_fact", 1.0),
        ("perturb_dec_fact", "0.1"),
    ],
)
def test_bad_linear_algebra_values_are_refused_by_name(field, value):
    with pytest.raises(ParameterError, match=field):
        SolverOptions(**{field: value})


def test_the_settings_are_part_of_the_solver_structure():
    assert SolverOptions().structure() != SolverOptions(mumps_mem_percent=50).structure()
    assert SolverOptions().structure() != SolverOptions(blas_threads=None).structure()


def test_the_bundled_openblas_gets_one_thread():
    if blas.threads() is None:
        pytest.skip("this CasADi build has no bundled OpenBLAS")
    blas.limit_threads(1)
    assert blas.threads() == 1
    blas.limit_threads(None)  # leaves it
    assert blas.threads() == 1


def _answer(defect_time_s: float, tf: float = 1.0):
    """An answer whose replay failed by twice the tolerance (less than the 32 times past
    which ocp.problems.braking.robust.mesh_factor refines by more than 2)."""
    return SimpleNamespace(
        stopping_time_s=tf, stats={"defect_time_s": defect_time_s}, replay_error=2 * MESH_TOLERANCE
    )


def test_a_defect_past_the_onset_doubles_n_only():
    t = TranscriptionOptions(nodes=50)
    layer = ONSET_LAYERS * ONSET_WIDTH * 2.0
    finer = refined(t, _answer(1.01 * layer, tf=2.0))
    assert (finer.nodes, finer.grading) == (100, t.grading)


def test_a_defect_at_the_onset_also_grades_the_onset_finer():
    t = TranscriptionOptions(nodes=50, grading=10.0)
    finer = refined(t, _answer(0.0))
    assert (finer.nodes, finer.grading) == (100, 10.0 * ONSET_REFINEMENT)
    capped = refined(finer, _answer(0.0))
    assert (capped.nodes, capped.grading) == (200, MAX_ONSET_GRADING)
    assert refined(capped, _answer(0.0)).grading == MAX_ONSET_GRADING


def test_an_ungraded_mesh_gets_an_onset_grading():
    finer = refined(TranscriptionOptions(nodes=40, grading=0.0), _answer(0.0))
    assert finer.grading == ONSET_REFINEMENT


def test_no_previous_answer_doubles_n_only():
    t = TranscriptionOptions(nodes=40)
    assert refined(t, None) == TranscriptionOptions(nodes=80)

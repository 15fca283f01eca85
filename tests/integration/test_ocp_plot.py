"""ocp.problems.braking.plotting.plot_braking leaves matplotlib's global backend alone and
writes atomically."""

import matplotlib

import ocp
from ocp.problems.braking.baselines import locked_wheel
from ocp.problems.braking.plotting import plot_braking


def test_plot_braking_keeps_the_backend_and_leaves_no_temporary(tmp_path, tire, car):
    problem = ocp.BrakingProblem(v0=10.0, slope_deg=0.0)
    result = ocp.solve_braking(problem, tire=tire, car=car)
    before = matplotlib.get_backend()
    matplotlib.use("svg")  # not Agg, so that a switch to Agg would show
    try:
        path = tmp_path / "braking.png"
        plot_braking(result, [locked_wheel(problem, tire=tire, car=car)], path)
        assert matplotlib.get_backend() == "svg"
    finally:
        matplotlib.use(before)
    assert path.read_bytes()[:4] == b"\x89PNG"
    assert [p.name for p in tmp_path.iterdir()] == ["braking.png"]

"""Shared fixtures and numerical helpers of the test suite."""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from tmeasy_sym.codegen.kernel_cache import LEVEL_ENV
from tmeasy_sym.params.parameters import TireParameters
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire

#: The suite compiles its kernels at -O0 (unless $TMEASY_KERNEL_LEVEL says otherwise):
#: it checks values, not speed (benchmarks/ measures that, at each kernel's own
#: level), and -O0 compiles several times faster: on a busy 2-core machine,
#: test_ocp_envelope.py and test_abs.py took 37 s at -O0, 47 s at -O1 and 49 s at
#: -O2 from an empty kernel cache, the NMPC's 946 kB step compiled in 3.8 s
#: instead of 18.9 s.  Set here, before any kernel is built, so the notebooks'
#: kernels and the child processes inherit it.  The tests of the levels themselves
#: remove it (monkeypatch.delenv).
os.environ.setdefault(LEVEL_ENV, "O0")

#: The modules of ``pytest -m quick``: one or more from each layer (parameters
#: and files, the characteristic and its derivatives, contact and road, the
#: dynamics and the quarter car, the OCP's building blocks and its generic
#: core, the import graphs, the paper's Fig. 5 hill, the CLI's help and fuzzed
#: user errors), chosen so the subset runs in
#: about a minute from an empty kernel cache.  README.md gives its time.
QUICK_MODULES = frozenset(
    {
        "unit/test_parameters.py",
        "unit/test_layout.py",
        "unit/test_io.py",
        "unit/test_files.py",
        "unit/test_output_safety.py",
        "unit/test_characteristic.py",
        "unit/test_combined.py",
        "unit/test_smooth.py",
        "unit/test_friction.py",
        "unit/test_derivatives.py",
        "unit/test_functions.py",
        "unit/test_road.py",
        "unit/test_contact_plane.py",
        "unit/test_contact_normal_force.py",
        "unit/test_dynamics.py",
        "unit/test_exact_form.py",
        "unit/test_reference_model.py",
        "unit/test_reference_car.py",
        "unit/test_chrono8_reference.py",
        "unit/test_ocp_problem.py",
        "unit/test_ocp_transcription.py",
        "unit/test_ocp_core.py",
        "unit/test_import_graph.py",
        "unit/test_ocp_import_graph.py",
        "unit/test_studies_analytic.py",
        "unit/test_cli_help.py",
        "integration/test_hill.py",
        "fuzz/test_fuzz_python.py",
    }
)


#: The costliest modules (or tests, by node id), about costliest first (their total
#: time in a full run from an empty kernel cache, ``--durations=0``): collected
#: first, so that under ``pytest -n auto`` they are spread over the workers at the
#: start and the run ends on short tests, instead of one worker finishing a lane
#: change while the other has nothing left.  Modules that load a kernel another one
#: compiles come later than it, so a worker does not wait for the other's compile:
#: the NMPC tests after notebook 09 (its per-sample step, some 16 s).  (The grouped
#: modules below are scheduled before all of these: see SHARED_FIXTURE_GROUPS.)
COSTLIEST_FIRST = (
    "integration/test_lane_change.py",
    "integration/test_notebooks.py::test_notebook_runs[09_closed_loop_abs]",
    "integration/test_notebooks.py",
    "integration/test_ocp_envelope.py",
    "integration/test_gsa.py",
    "integration/test_ocp_budget.py",
    "integration/test_ocp_starts.py",
    "unit/test_chrono8_camber.py",
    "integration/test_studies_cli.py",
    "unit/test_kernel_cache_faults.py",
    "integration/test_ocp_two_track.py",
    "integration/test_cli_json.py",
    "integration/test_fmu.py",
    "unit/test_fit.py",
    "integration/test_codegen_hill.py",
    "integration/test_abs.py",
    "unit/test_ocp_structured.py",
    "integration/test_ocp_accuracy.py",
    "unit/test_chrono8.py",
    "unit/test_derivatives.py",
    "integration/test_launch.py",
)
#: Modules whose tests share a costly module-scoped fixture (a solve, a build), by
#: the ``xdist_group`` they run in (``--dist loadgroup`` in pyproject.toml): a group
#: runs on one worker, in the order above, so its fixtures are not computed on both.
#: pytest-xdist hands out the groups first, the largest (most tests) first, before
#: the single tests in collection order.  The lane change and the two-track stop
#: share one group: both load the vehicle's compiled interval derivatives (some 20 s
#: of compiling at -O0), and in two groups they started together on the two workers,
#: the second waiting for the first's compile (the two-track fixture took 39 s
#: instead of 9 s).
SHARED_FIXTURE_GROUPS = {
    "integration/test_lane_change.py": "vehicle-interval-blocks",
    "integration/test_lane_change_on_core.py": "vehicle-interval-blocks",
    "integration/test_ocp_two_track.py": "vehicle-interval-blocks",
    "integration/test_abs_fmu.py": "integration/test_abs_fmu.py",
    "integration/test_fmu.py": "integration/test_fmu.py",
    "integration/test_ocp_braking.py": "integration/test_ocp_braking.py",
    "unit/test_fit.py": "unit/test_fit.py",
    "unit/test_ocp_core_slips.py": "unit/test_ocp_core_slips.py",
}


def pytest_collection_modifyitems(config, items):
    """Mark the tests of :data:`QUICK_MODULES` ``quick``, group those of
    :data:`SHARED_FIXTURE_GROUPS` and put :data:`COSTLIEST_FIRST` first; a name
    that names no module fails."""
    root = Path(__file__).parent
    listed = {n.split("::")[0] for n in COSTLIEST_FIRST}
    named = QUICK_MODULES | set(SHARED_FIXTURE_GROUPS) | listed
    missing = sorted(name for name in named if not (root / name).is_file())
    if missing:
        raise pytest.UsageError(f"tests/conftest.py: a module list names no module: {missing}")
    rank, relatives, base = {}, {}, root.resolve()
    for item in items:
        path = str(item.fspath)
        if path not in relatives:  # one resolve per module, not per test
            relatives[path] = Path(path).resolve().relative_to(base).as_posix()
        relative = relatives[path]
        if relative in QUICK_MODULES:
            item.add_marker(pytest.mark.quick)
        if relative in SHARED_FIXTURE_GROUPS:
            item.add_marker(pytest.mark.xdist_group(SHARED_FIXTURE_GROUPS[relative]))
        node = f"{relative}::{item.name}"
        rank[item] = next(
            (k for k, n in enumerate(COSTLIEST_FIRST) if node == n or relative == n),
            len(COSTLIEST_FIRST),
        )
    items.sort(key=rank.__getitem__)  # stable: the rest in their order


def hmmwv_like_tire(**changes) -> TireParameters:
    """A load-dependent, anisotropic tire with the values of Chrono's HMMWV
    TMeasy file (BSD-3), written out so that unit tests need no data files."""
    values = dict(
        name="hmmwv-like",
        FzN=8562.8266,
        dFx0=151447.29,
        FxM=7575.3614,
        sxM=0.12,
        FxS=4657.9208,
        sxS=0.9,
        dFx0_2=236412.79,
        FxM_2=12808.276,
        sxM_2=0.15,
        FxS_2=8625.3352,
        sxS_2=0.95,
        dFy0=50931.693,
        FyM=6615.0404,
        syM=0.38786,
        FyS=6091.5092,
        syS=0.82534,
        dFy0_2=94293.847,
        FyM_2=12509.947,
        syM_2=0.38786,
        FyS_2=11443.875,
        syS_2=0.91309,
        cx=185004.42,
        cy=164448.37,
        dx=3700.0,
        dy=3488.0,
        vN=0.05,
        r0=0.4699,
        width=0.3175,
        cz1=411121.0,
        cz2=411121.0,
        dz=3900.0,
    )
    values.update(changes)
    return TireParameters(**values)


@pytest.fixture
def tire() -> TireParameters:
    return paper_tire()


@pytest.fixture
def car():
    return paper_quarter_car()


@pytest.fixture
def hmmwv() -> TireParameters:
    return hmmwv_like_tire()


@pytest.fixture(params=["cubic", "parabolic"])
def shape(request) -> str:
    return request.param


def central_difference_jacobian(
    f, x: np.ndarray, h: np.ndarray, *, batch: bool = False
) -> np.ndarray:
    """Central finite differences of a vector function f at x with steps h,
    Richardson-extrapolated from h and h/2 (truncation error O(h^4)).

    ``batch``: f takes the 4 n points (n = x.size) as the columns of one
    (n, 4 n) array and returns their values as the columns of an (m, 4 n)
    array (a mapped CasADi Function: one call instead of 4 n); the same
    differences, column by column.
    """
    x = np.asarray(x, dtype=float)
    if batch:
        E = np.diag(np.asarray(h, dtype=float))
        Y = np.asarray(f(np.hstack([x[:, None] + E, x[:, None] - E,
                                    x[:, None] + E / 2, x[:, None] - E / 2])))  # fmt: skip
        Y = Y.reshape(-1, 4 * x.size)
        n = x.size
        d1 = (Y[:, :n] - Y[:, n : 2 * n]) / (2 * h)
        d2 = (Y[:, 2 * n : 3 * n] - Y[:, 3 * n :]) / h
        return (4 * d2 - d1) / 3
    columns = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = h[i]
        d1 = (np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * h[i])
        d2 = (np.asarray(f(x + e / 2)) - np.asarray(f(x - e / 2))) / h[i]
        columns.append((4 * d2 - d1) / 3)
    return np.column_stack(columns)


def jacobian_function(F: ca.Function, inputs: list[str], wrt: list[str]) -> ca.Function:
    """Function of the named inputs returning the Jacobian of all outputs
    (stacked) with respect to the inputs ``wrt`` (stacked)."""
    args = {n: ca.MX.sym(n, F.size1_in(n), F.size2_in(n)) for n in inputs}
    out = F(**args)
    y = ca.vertcat(*[ca.vec(out[n]) for n in F.name_out()])
    z = ca.vertcat(*[args[n] for n in wrt])
    return ca.Function("J", [args[n] for n in inputs], [y, ca.jacobian(y, z)], inputs, ["y", "J"])


__all__ = ["central_difference_jacobian", "hmmwv_like_tire", "jacobian_function", "replace"]


@pytest.fixture
def aniso_tire() -> TireParameters:
    """Anisotropic (hx != 1, sxM != syM) and load-dependent: Chrono's HMMWV values."""
    return hmmwv_like_tire()

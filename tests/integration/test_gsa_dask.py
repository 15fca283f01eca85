"""The study on Dask distributed: bitwise the same on 1 and 2 workers, complete
after a worker dies mid-run, and the same after an interruption and --resume."""

from __future__ import annotations

import dataclasses
import os
import sys
from pathlib import Path

import cloudpickle
import pytest

from studies.gsa import Ishigami, make_study, run_study
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire

# The plug-ins below are shipped to the workers by value (this module is not
# importable there).
cloudpickle.register_pickle_by_value(sys.modules[__name__])

TIRE, CAR = paper_tire(), paper_quarter_car()


def rows_text(out: Path) -> list[str]:
    return [p.read_text() for p in sorted((out / "rows").glob("batch_*.jsonl"))]


def test_two_workers_give_bitwise_the_rows_and_indices_of_one(tmp_path):
    study = make_study(
        method="morris",
        outputs=["creep_velocity_mm_s", "oscillation_frequency_hz"],
        params=["vN", "cx"],
        tire=TIRE,
        car=CAR,
        n=2,
        batch_size=2,
    )
    one = run_study(study, tmp_path / "one", workers=1, progress=False)
    two = run_study(study, tmp_path / "two", workers=2, progress=False)
    assert one.to_dict() == two.to_dict()  # == on floats: bitwise
    assert rows_text(tmp_path / "one") == rows_text(tmp_path / "two")
    assert one.status_counts["creep_velocity_mm_s"] == {"ok": 6}


@dataclasses.dataclass(frozen=True)
class KillsItsWorkerOnce(Ishigami):
    """Ishigami whose first call anywhere kills the worker process (marker file)."""

    marker: str = ""

    def __call__(self, values, gradient):
        if not os.path.exists(self.marker):
            Path(self.marker).write_text("killed once")
            os._exit(1)  # the worker process dies mid-task
        return Ishigami.__call__(self, values, gradient)


def test_a_killed_worker_loses_nothing(tmp_path):
    marker = tmp_path / "marker"
    killer = make_study(
        method="sobol",
        outputs=["ishigami"],
        tire=TIRE,
        car=CAR,
        n=16,
        plugins=[KillsItsWorkerOnce(marker=str(marker))],
    )
    plain = make_study(method="sobol", outputs=["ishigami"], tire=TIRE, car=CAR, n=16,
                       plugins=[Ishigami()])  # fmt: skip
    killed = run_study(killer, tmp_path / "killed", workers=2, progress=False)
    assert marker.read_text() == "killed once"
    assert killed.status_counts == {"ishigami": {"ok": 16 * 5}}
    reference = run_study(plain, tmp_path / "plain", progress=False)
    assert killed.to_dict() == reference.to_dict()


CALLS = {"n": 0}


@dataclasses.dataclass(frozen=True)
class InterruptedOnce(Ishigami):
    """Ishigami that interrupts the study at its 20th call while the marker exists."""

    marker: str = ""

    def __call__(self, values, gradient):
        CALLS["n"] += 1
        if CALLS["n"] >= 20 and os.path.exists(self.marker):
            os.remove(self.marker)
            raise KeyboardInterrupt
        return Ishigami.__call__(self, values, gradient)


def test_resume_after_an_interruption_gives_the_same_indices(tmp_path):
    marker = tmp_path / "marker"
    marker.write_text("")
    plugin = InterruptedOnce(marker=str(marker))
    study = make_study(
        method="morris", outputs=["ishigami"], tire=TIRE, car=CAR, n=10, plugins=[plugin]
    )
    out = tmp_path / "study"
    with pytest.raises(KeyboardInterrupt):
        run_study(study, out, progress=False)
    written = rows_text(out)
    assert len(written) == 2  # batches of 8: the third was cut at its 4th sample
    (out / "rows" / ".batch_00002.jsonl.x.tmp").write_text('{"id": 16')  # a torn write
    with pytest.raises(Exception, match="--resume"):
        run_study(study, out, progress=False)
    resumed = run_study(study, out, resume=True, progress=False)
    assert (resumed.evaluated, resumed.reused) == (40 - 16, 16)
    assert rows_text(out)[:2] == written
    fresh = run_study(study, tmp_path / "fresh", progress=False)
    assert resumed.to_dict() == fresh.to_dict()


def test_resume_refuses_the_same_inputs_in_another_order(tmp_path):
    first = make_study(method="morris", outputs=["ishigami"], tire=TIRE, car=CAR, n=2,
                       params=["x1", "x2", "x3"], plugins=[Ishigami()])  # fmt: skip
    other = make_study(method="morris", outputs=["ishigami"], tire=TIRE, car=CAR, n=2,
                       params=["x2", "x1", "x3"], plugins=[Ishigami()])  # fmt: skip
    run_study(first, tmp_path, progress=False)
    with pytest.raises(Exception, match="another study"):
        run_study(other, tmp_path, resume=True, progress=False)

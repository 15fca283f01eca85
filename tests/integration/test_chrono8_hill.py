"""The chrono8 convention reaches the hill: the creep at stand-still scales with 1/hx.

At rest (Omega = 0) the holding force F needs the slip velocity
v = vN*F/(hx*dFx0) with the paper's vTx = vN, and v = vN*F/dFx0 with Chrono's
vTx = vN*hx (docs/model/chrono.md): the paper's creep is 1/hx times Chrono's.
"""

from __future__ import annotations

import json
import math

import pytest

from tests import chrono8_reference as ref
from tmeasy_sym.cli.main import main
from tmeasy_sym.params.sets import paper_quarter_car
from tmeasy_sym.params.tires import load_tire


def creep(capsys, *argv) -> float:
    assert main(["hill", "--tire", "hmmwv", *argv, "--json", "--quiet"]) == 0
    return json.loads(capsys.readouterr().out)["creep_velocity_mm_s"]


def test_hill_creep_ratio_is_one_over_hx(capsys):
    car = paper_quarter_car()
    Fz = car.m * car.g * math.cos(math.radians(15.0))  # the hill's slope
    hx, _ = ref.normalizing_factors(load_tire("hmmwv"), Fz)
    assert hx < 0.5  # far from 1: the conventions differ by a factor > 2
    paper, chrono = creep(capsys), creep(capsys, "--convention", "chrono8")
    assert paper / chrono == pytest.approx(1.0 / hx, rel=1e-3)

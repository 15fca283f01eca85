"""The transcription's moving bound values by hand (ocp.transcription.bound_terms)."""

from __future__ import annotations

import pytest

from ocp.states import SIGMA_MAX
from ocp.transcription import bound_terms


def test_bound_terms_by_hand():
    # sigma_lock: a wheel locked at 2 v0 has |sxN| = 2 v0/vN = 2*20/0.1 = 400, scaled
    # by sigma = 0.25: 1600.  sigma_max: SIGMA_MAX/hx = 0.9/2 = 0.45, scaled: 1.8.
    out = bound_terms({"v": 20.0, "vN": 0.1, "sigma": 0.25, "hx": 2.0})
    assert SIGMA_MAX == 0.9
    assert float(out["sigma_lock"]) == pytest.approx(1600.0, rel=1e-14)
    assert float(out["sigma_max"]) == pytest.approx(1.8, rel=1e-14)

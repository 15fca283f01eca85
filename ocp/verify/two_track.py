"""The two-track vehicle's DAE on IDAS, one mesh interval at a time (the vehicle OCPs' replays).

The replays of the two-track stop (:mod:`ocp.problems.two_track_braking.replay`)
and of the lane change (:mod:`ocp.problems.lane_change.replay`) integrate the
model :func:`tmeasy_sym.model.vehicle_functions.two_track_function` (torque
brakes, load transfer as a DAE) under the NLP's controls with
:func:`interval_integrator`, to :data:`ocp.verify.replay.IDAS_OPTIONS`.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from tmeasy_sym.cache import keyed_cache
from tmeasy_sym.model.vehicle import ALGEBRAIC, STATES
from tmeasy_sym.model.vehicle_functions import two_track_function, two_track_layout
from tmeasy_sym.sim.simulation import structure_key

from .replay import IDAS_OPTIONS, SUBSTEPS

_INTEGRATORS = keyed_cache("ocp.verify.two_track._INTEGRATORS")


def interval_integrator(tire, substeps: int = SUBSTEPS) -> ca.Function:
    """IDAS over one interval of length h, constant controls u, ``substeps`` output points.

    ``(x0, z0, p) -> (xf, zf)`` with p = (h, u (5), road, p_tire, p_vehicle).  One
    call per interval, so that IDAS starts afresh (its consistent initial
    condition) at each jump of the controls.  The two-track stop's replay and the
    lane change's use it.
    """
    key = (structure_key(tire), substeps)
    if key not in _INTEGRATORS:
        F = two_track_function(tire, "SX", "dae", "torque")
        layout = two_track_layout(tire)
        x, z = ca.SX.sym("x", len(STATES)), ca.SX.sym("z", len(ALGEBRAIC))
        p = ca.SX.sym("p", 6 + layout.size)
        parts = [layout.part(p[6:], g) for g in ("road", "tire", "vehicle")]
        inputs = ca.vertcat(p[1], 0.0, 0.0, 0.0, 0.0, p[2:6])
        ode, alg = F(x, z, inputs, *parts)[:2]
        dae = {"x": x, "z": z, "p": p, "ode": p[0] * ode, "alg": alg}
        grid = np.linspace(0.0, 1.0, substeps + 1)[1:]
        _INTEGRATORS[key] = ca.integrator("two_track_replay", "idas", dae, 0.0, grid, IDAS_OPTIONS)
    return _INTEGRATORS[key]

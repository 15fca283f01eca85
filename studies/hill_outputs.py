"""The hill outputs and their derivatives from the sampled chain.

Every output is a function of the samples (state, Fx and their rates at the
event and fixed times, :mod:`studies.chain`) and of the event times, which
are themselves defined implicitly (:mod:`studies.events`).  With the
Jacobian of the samples at fixed times (forward sensitivities), the implicit
function theorem gives the event derivatives:

- stop time, v(t_s; p) = 0:  dt_s/dp = -(dv/dp)(t_s) / (dv/dt)(t_s);
- stop position x(t_s; p):  dx_s/dp = (dx/dp)(t_s) + v(t_s)*dt_s/dp, and the
  second term vanishes because v(t_s) = 0;
- crossing c, Fx(c; p) - Fx(t_end; p) = 0:
  dc/dp = -((dFx/dp)(c) - (dFx/dp)(t_end)) / (dFx/dt)(c);
- frequency f = 0.5*(n - 1)/(c_last - c_first):
  df/dp = -f*(dc_last/dp - dc_first/dp)/(c_last - c_first).

The creep outputs use the fixed times of hill_summary (10 s and 90 s).
"""

from __future__ import annotations

import math

import numpy as np

from .events import CREEP_END, CREEP_START, ROW, HillEvents

#: Simulation outputs of the hill and their units.
OUTPUT_UNITS = {
    "stop_time_s": "s",
    "stop_position_m": "m",
    "oscillation_frequency_hz": "Hz",
    "hold_force_N_at_90s": "N",
    "creep_velocity_mm_s": "mm/s",
    "creep_distance_mm": "mm",
}


def hill_outputs(S: np.ndarray, dS: np.ndarray, events: HillEvents):
    """Values and derivatives of the hill outputs.

    Parameters
    ----------
    S : ndarray, (len(SAMPLE_ROWS), k)
        Samples at ``events.times``.
    dS : ndarray, (len(SAMPLE_ROWS), k, m)
        Their derivatives along m parameter directions at fixed times.
    events : HillEvents

    Returns
    -------
    values : dict of float, keyed as OUTPUT_UNITS
    derivatives : dict of ndarray (m,), same keys
    """
    col = {label: j for j, label in enumerate(events.labels)}
    s, end = col["stop"], col["hold_end"]
    a, b = col["creep_start"], col["creep_end"]
    dts = -dS[ROW["v"], s] / S[ROW["dv_dt"], s]
    values = {
        "stop_time_s": events.time("stop"),
        "stop_position_m": S[ROW["x"], s],
        "hold_force_N_at_90s": S[ROW["Fx"], b],
        "creep_velocity_mm_s": -(S[ROW["x"], b] - S[ROW["x"], a])
        / (CREEP_END - CREEP_START)
        * 1e3,
        "creep_distance_mm": (S[ROW["x"], a] - S[ROW["x"], b]) * 1e3,
    }
    derivatives = {
        "stop_time_s": dts,
        "stop_position_m": dS[ROW["x"], s] + S[ROW["v"], s] * dts,
        "hold_force_N_at_90s": dS[ROW["Fx"], b],
        "creep_velocity_mm_s": -(dS[ROW["x"], b] - dS[ROW["x"], a])
        / (CREEP_END - CREEP_START)
        * 1e3,
        "creep_distance_mm": (dS[ROW["x"], a] - dS[ROW["x"], b]) * 1e3,
    }
    values["oscillation_frequency_hz"], derivatives["oscillation_frequency_hz"] = _frequency(
        S, dS, events, col, end
    )
    return {k: float(values[k]) for k in OUTPUT_UNITS}, {k: derivatives[k] for k in OUTPUT_UNITS}


def _frequency(S, dS, events, col, end):
    m = dS.shape[2]
    if "first" not in col:
        return math.nan, np.full(m, math.nan)

    def crossing_rate(label):
        j = col[label]
        return -(dS[ROW["Fx"], j] - dS[ROW["Fx"], end]) / S[ROW["dFx_dt"], j]

    span = events.time("last") - events.time("first")
    f = 0.5 * (events.crossings - 1) / span
    return f, -f * (crossing_rate("last") - crossing_rate("first")) / span

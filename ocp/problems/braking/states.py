"""The OCP's wheel state: a slip variable instead of the wheel speed Omega.

Why
---
Near stand-still everything the tire does depends on the slip velocity
v - r*Omega relative to r*|Omega| + vN, i.e. on millimetres per second,
while v and Omega themselves are scaled by v0 (tens of m/s).  With (v, Omega)
as NLP variables the Newton steps IPOPT takes at the end of the stop are
huge in slip terms, and it cycled there for hundreds of iterations
(measured: 1 to 8 of the 15 grid cases at the iteration limit at N = 60,
depending on the barrier and mesh settings).  The slip variable

    sigma = (r*Omega - v) / (r*Omega*hx + vN)         (Omega >= 0)

is the paper's modified longitudinal slip sxN (eq. 4) wherever
r*Omega >= eps_v (the smoothing width of |r*Omega|), is O(sxM) throughout
the stop and keeps the nonlinearity of the characteristic at O(1) in the
scaled variable at any speed.  It is only a change of variables: the model
is evaluated at the exact Omega,

    r*Omega = (v + sigma*vN) / (1 - sigma*hx)          (sigma*hx < 1),

and sigma obeys dsigma/dt = (dsigma/dv)*dv/dt + (dsigma/dOmega)*dOmega/dt.
Omega >= 0 becomes v + sigma*vN >= 0 (the locked wheel is sigma = -v/vN);
Omega = v = 0 is sigma = v = 0.  Being a variable, sigma can be bounded,
and an interior-point method keeps bounded variables strictly inside their
bounds at every iteration (see ``slip_margin`` of
:class:`.problem.BrakingProblem`).
"""

from __future__ import annotations

# The change of variables itself is the core's (the launch and any problem with
# a slip variable use it too); this module adds the braking transcription's bound.
from ...core.slip import slip_rate, slip_variable, wheel_speed

__all__ = ["SIGMA_MAX", "slip_rate", "slip_variable", "wheel_speed"]

#: Largest sigma*hx allowed without a slip bound (the map to Omega needs sigma*hx < 1).
SIGMA_MAX = 0.9

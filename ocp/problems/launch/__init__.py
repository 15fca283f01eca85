"""The standing start: maximum distance in a time, or minimum time to a distance.

Built on :mod:`ocp.core` (the problem and its Radau transcription, the
tire's peak at a load, :mod:`ocp.core.tire`), :mod:`ocp.verify` (the IDAS
replay and its :data:`~ocp.verify.replay.MESH_TOLERANCE`) and :mod:`ocp.drive` (starts, meshes,
baselines, time budget) and tmeasy_sym's ``quarter_car_torque_function``
only.  Entry :func:`solve_launch`; data :class:`LaunchProblem`; the bound
:func:`launch_bound`, and the tighter one with the tire's force build-up
:func:`tire_dynamics_bound` (:mod:`.tire_bound`); the ``tmeasy launch``
command in :mod:`.cli`.

What the optimal launch does
----------------------------
From rest the tire has no force: the patch must first deflect by about
FxM/cx (1.8 cm for the paper's tire), and the deflection grows with the
slip *velocity* r*Omega - v, not with the slip (eq. 20).  At rest every
spinning wheel has sxN ~ 1 (vN = 0.05 m/s is all the denominator holds),
while the slip of maximum force sM = 0.1 means a slip velocity of only
sM*vN/(1 - sM) = 5.6 mm/s there.  The optimum (paper tire, flat, 2 s):
full torque for ~0.05 s, the wheel spins up to r*Omega ~ 8 m/s (sxN ~ 0.96),
the force rises to ~FS within 0.04 s; then a short negative torque brings
the wheel down to sxN ~ 0.2, and the slip falls to sxM/hx by ~0.4 s while
the force creeps from FS to FM; from there TD ~ 995 N m holds the slip at
the peak.  Even so the tire gives less than FM early on: by eqs. 15 and 20
Fx = (f*cx*xe + dx*vTx*F(s))/(f + dx*vTx), a weighted mean of cx*xe and
F(s) <= FM, and cx*xe approaches F(s) only at the rate
vTx*(F - cx*xe)/(vTx*dx + f), slow at low speed.  So the optimum lies below
the point-mass bound, 1.3 % for the paper's tire (15.789 of 16.0 m, the
same 0.9868 at N = 40, 80 and 160) and 6 % for the hmmwv tire, whose
sliding force is 0.61 of its peak.  :func:`tire_dynamics_bound` measures
the tire's share: with the wheel speed free (any torque, no inertia) the
paper tire reaches at most about 15.91 m and the hmmwv tire 17.80 m (0.946
of its point mass); at 1500 N m the paper car's spin-up is torque-limited
(3000 N m: 15.831 m, 5000 N m: 15.870 m).

The slip handling chosen, and why (measured, paper tire, flat, T = 2 s, N = 40;
iterations from the grip start / the rolling start)
----------------------------------------------------------------------
- The slip bound sxN <= 0.99*sxM/hx from t = 0 (the user's bound): 110 / 60
  iterations and 7.30 m, 0.46 of the bound: the bound allows a slip velocity
  of millimetres per second at rest and the patch takes seconds to deflect.
- The slip variable sigma (:class:`ocp.core.SlipVariable`, the braking's
  state) free up to |sigma*hx| <= 0.98 in an onset window of 0.5 s, bounded
  after it: 90 / 123 iterations, 15.41 / 14.89 m: the map
  r*Omega = (v + sigma*vN)/(1 - sigma*hx) caps the spin at rest
  (r*Omega <= 2.5 m/s at 0.98, 0.45 m/s at 0.9: 0.973 of the bound) and makes
  the spin-up strongly nonlinear in sigma.
- Omega as the state with the bound as the linear inequality
  r*Omega*(1 - sb*hx) - v - sb*vN <= 0 (sb = 0.99*sxM/hx) after a 0.5 s
  window ("bounded"): 42 / 54 iterations, 15.788 m; but on the hmmwv tire
  at +10 deg the window is too short (its slip stays above sxM until
  ~0.35 s with the force still building): 53 iterations to 0.901 of the
  bound against 0.923 free.
- Omega as the state and the slip free ("free", the default): 35 / 53
  iterations, 15.789 m; over paper and hmmwv at -10, 0 and +10 deg the grip
  start takes 29 to 39 iterations.  IPOPT did not cycle at the kink of the
  characteristic at sM although the optimum's slip sits on it (Radau
  collocation, scaled states, piecewise-constant TD; the cycling the
  braking OCP saw was with the slip variable at stand-still).
So "free" is the default; ``launch_ocp(..., slip="bounded" | "variable")``
keeps the others for comparison.
"""

from .formulation import launch_ocp
from .problem import ImpossibleLaunchError, LaunchBound, LaunchProblem, launch_bound
from .solve import LaunchResult, solve_launch
from .tire_bound import BoundGrid, TireDynamicsBound, tire_dynamics_bound

__all__ = [
    "BoundGrid",
    "ImpossibleLaunchError",
    "LaunchBound",
    "LaunchProblem",
    "LaunchResult",
    "TireDynamicsBound",
    "launch_bound",
    "launch_ocp",
    "solve_launch",
    "tire_dynamics_bound",
]

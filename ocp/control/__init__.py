"""Closed-loop optimal braking: a real-time NMPC with an online friction estimate.

The controller (issue 27) brakes the quarter car to stand-still on a road it
does not know, from the measured state:

- :mod:`ocp.control.formulation`: the short-horizon problem of one sample
  (the plant's model with the estimated friction, the point-mass terminal
  cost, the soft slip bound) and the extended Kalman filter on mu;
- :mod:`ocp.control.step`: the per-sample work as one CasADi Function
  (estimator, shift, one Gauss-Newton SQP step whose QP is solved by the
  fixed-step interior-point method of :mod:`ocp.control.qp`);
- :mod:`ocp.control.kernel`: that Function as generated C from the kernel cache;
- :mod:`ocp.control.plant`: the IDAS plant on the true road;
- :mod:`ocp.control.loop`: :func:`run_abs`, the closed loop (or the slip
  controller, sampled alike);
- :mod:`ocp.control.cli`: ``tmeasy abs``;
- :mod:`ocp.control.fmu`: the per-sample work as a co-simulation FMU
  (``tmeasy fmu --model nmpc-abs``, through the entry-point group
  ``tmeasy.fmu_models``), for a HIL loop.

It builds on the braking problem's data and baselines (:mod:`ocp.problems.braking.problem`,
:mod:`ocp.problems.braking.baselines`) and on tmeasy_sym's model Functions; why its
short-horizon NLP is not ocp.core's Radau transcription is said in
:mod:`ocp.control.formulation`.

Measured (paper tire, paper car, 20 m/s, TBmax = 2000 N m, the defaults:
Ts = 2 ms, H = 0.05 s, N = 10; ``tmeasy abs --v0 20 ...``): the stopping
distance over the open-loop optimum's, and the slip controller's over the
optimum's; every car held at the end, every noise-free stop no longer than
the slip controller's:

===================  ==============  ==============  ===========================
road                 noise 0         noise 0.02      slip controller / optimum
===================  ==============  ==============  ===========================
mu 1.0               1.0052          1.0110          1.0061
mu 0.5               1.0026          1.0091          1.0039
mu 0.3               1.0017          1.0086          1.0025
jump 10:1.0,0.3      1.0073          1.0289          1.0370
jump 10:0.3,1.0      1.0014          1.0074          1.0026
jump 5:1.0,0.5       1.0059          1.0170          1.0160
slope +10 deg        1.0052          (not run)       1.0061
slope -10 deg        1.0048          (not run)       1.0060
hmmwv tire           1.0065          (not run)       1.2664
hmmwv, 10:1.0,0.3    0.9943          (not run)       1.3020
===================  ==============  ==============  ===========================

Without ``NmpcOptions.weight_trust`` (the step damped in the slip's units) the
brake cycled from sample to sample after the 1.0 -> 0.3 jump (between 0 and
about 600 N m, the mean slip below the new peak: 1.0233, 1.0687 with noise)
and on the hmmwv tire (1.0952).  With noise the friction estimate still
drifts low in the last metres of a stop (to 0.08 on mu = 0.3).
"""

from .loop import AbsRun, run_abs
from .options import EstimatorOptions, NmpcOptions

__all__ = ["AbsRun", "EstimatorOptions", "NmpcOptions", "run_abs"]

"""Closed-loop optimal braking: a real-time NMPC with an online friction estimate.

The controller (issue 27) brakes the quarter car to stand-still on a road it
does not know, from the measured state:

- :mod:`ocp.control.formulation`: the short-horizon problem of one sample
  (the plant's model with the estimated friction, the point-mass terminal
  cost, the soft slip bound) and the extended Kalman filter on mu;
- :mod:`ocp.control.step`: the per-sample work as one CasADi Function
  (estimator, shift, one Gauss-Newton SQP step with ``qrqp``);
- :mod:`ocp.control.kernel`: that Function as generated C from the kernel cache;
- :mod:`ocp.control.plant`: the IDAS plant on the true road;
- :mod:`ocp.control.loop`: :func:`run_abs`, the closed loop (or the slip
  controller, sampled alike);
- :mod:`ocp.control.cli`: ``tmeasy abs``.

It builds on the braking problem's data and baselines (:mod:`ocp.problem`,
:mod:`ocp.baselines`) and on tmeasy_sym's model Functions; why its
short-horizon NLP is not ocp.core's Radau transcription is said in
:mod:`ocp.control.formulation`.
"""

from .loop import AbsRun, run_abs
from .options import EstimatorOptions, NmpcOptions

__all__ = ["AbsRun", "EstimatorOptions", "NmpcOptions", "run_abs"]

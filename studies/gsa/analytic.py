"""An analytic output plug-in: the Ishigami function, the test case of SALib.

f(x) = sin(x1) + a*sin(x2)^2 + b*x3^4*sin(x1), x_i uniform on [-pi, pi],
a = 7, b = 0.1 (Ishigami & Homma 1990).  Its indices are known in closed form
(Sobol' & Levitan 1999; Saltelli et al. 2008, "Global Sensitivity Analysis.
The Primer", section 4.5):

    V = a^2/8 + b*pi^4/5 + b^2*pi^8/18 + 1/2,
    V1 = (1 + b*pi^4/5)^2/2,  V2 = a^2/8,  V3 = 0,
    VT1 = V1 + 8*b^2*pi^8/225,  VT2 = V2,  VT3 = 8*b^2*pi^8/225,

S_i = V_i/V and ST_i = VT_i/V.  The plug-in also gives the exact gradient,
so DGSM can be run on it.

A plug-in is any object with the attributes of :class:`Ishigami`; the
runner ships it to the workers by pickling, so it must be importable there
(or pickled by value).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Ishigami:
    """The Ishigami function as a study output ``ishigami``.

    Attributes
    ----------
    a, b : float
        The function's constants (7 and 0.1 in SALib).
    """

    a: float = 7.0
    b: float = 0.1
    name: str = "ishigami"
    outputs: tuple[str, ...] = ("ishigami",)
    inputs: tuple[str, ...] = ("x1", "x2", "x3")
    gradients: bool = True

    @property
    def bounds(self) -> dict[str, tuple[float, float]]:
        """Each input uniform on [-pi, pi]."""
        return {n: (-math.pi, math.pi) for n in self.inputs}

    def __call__(self, values: dict[str, float], gradient: bool) -> dict:
        """``{"ishigami": (f, {x_i: df/dx_i} or None)}`` at ``values``."""
        x1, x2, x3 = (float(values[n]) for n in self.inputs)
        f = math.sin(x1) + self.a * math.sin(x2) ** 2 + self.b * x3**4 * math.sin(x1)
        grad = None
        if gradient:
            grad = {
                "x1": math.cos(x1) * (1 + self.b * x3**4),
                "x2": 2 * self.a * math.sin(x2) * math.cos(x2),
                "x3": 4 * self.b * x3**3 * math.sin(x1),
            }
        return {"ishigami": (f, grad)}

    def indices(self) -> dict[str, dict[str, float]]:
        """The closed-form S1 and ST of each input (module docstring)."""
        a, b, pi4 = self.a, self.b, math.pi**4
        V = a**2 / 8 + b * pi4 / 5 + b**2 * pi4**2 / 18 + 0.5
        V1, V2, VT3 = (1 + b * pi4 / 5) ** 2 / 2, a**2 / 8, 8 * b**2 * pi4**2 / 225
        return {
            "x1": {"S1": V1 / V, "ST": (V1 + VT3) / V},
            "x2": {"S1": V2 / V, "ST": V2 / V},
            "x3": {"S1": 0.0, "ST": VT3 / V},
        }

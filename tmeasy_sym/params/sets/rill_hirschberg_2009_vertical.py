"""The paper's quarter car (Rill & Hirschberg 2009, section 4) given vertical dynamics.

The paper's car is rigid in the vertical and gives no vertical tire data;
every vertical value here is assumed (typical of a passenger-car tire and
corner), chosen so that at its static load the car is the paper's:

- tire: cz1 = 190 kN/m at FzN and cz2 = 206 kN/m at 2*FzN (a slightly
  progressive tire), vertical damping dz = 250 N/(m/s); the paper's radius
  r = 0.3 m is read as the loaded radius at FzN = m*g*cos(15 deg), so the
  unloaded radius is r0 = 0.3 m + dzN (dzN = 20.9 mm) and rD_weight = 0
  makes rD = rS = 0.3 m there, as in the paper;
- car: the paper's m = 400 kg split into 360 kg chassis and 40 kg wheel;
  suspension 20 kN/m and 1500 N/(m/s) (body mode 1.2 Hz, damping ratio 0.28;
  wheel hop about 11 Hz).
"""

from __future__ import annotations

import dataclasses

from ..layout import TireValues
from ..parameters import TireParameters
from ..vertical import VerticalCarParameters, nominal_deflection
from .rill_hirschberg_2009 import tire as paper_tire

SOURCE = "Rill & Hirschberg 2009, section 4; vertical values assumed"

#: Loaded radius of the paper's wheel at FzN [m].
LOADED_RADIUS = 0.3


def tire() -> TireParameters:
    """The paper's tire with the assumed vertical data (see the module docstring)."""
    base = dataclasses.replace(
        paper_tire(),
        name="paper-vertical",
        source=SOURCE,
        cz1=190e3,
        cz2=206e3,
        dz=250.0,
        rD_weight=0.0,
        assumed=(*paper_tire().assumed, "cz1", "cz2", "dz", "rD_weight"),
    )
    dzN = float(nominal_deflection(TireValues.numeric(base)))
    return dataclasses.replace(base, r0=LOADED_RADIUS + dzN, assumed=(*base.assumed, "r0"))


def car() -> VerticalCarParameters:
    """The paper's 400 kg quarter car as 360 kg chassis and 40 kg wheel."""
    return VerticalCarParameters(
        chassis_mass=360.0,
        wheel_mass=40.0,
        Theta=1.2,
        spring_stiffness=20e3,
        damper=1500.0,
        g=9.81,
    )

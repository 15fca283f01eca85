"""The example of G. Rill, W. Hirschberg, "Dynamic tire forces with smooth
transition to stand-still", EUROMECH Solid Mechanics Conference, Lisbon 2009,
section 4 (docs/model/quarter_car.md#parameters).

The paper gives one value per characteristic parameter (no load dependence)
and no lateral data.  Values the paper does not give are marked "assumed" here and
listed in the tire's ``assumed`` field (shown by ``tmeasy tires``).
"""

from __future__ import annotations

import math

from ..parameters import QuarterCarParameters, TireParameters

SOURCE = "Rill & Hirschberg 2009, section 4 (Fig. 5)"

#: Slope of the paper's hill [deg].
ALPHA_DEG = 15.0


def tire() -> TireParameters:
    """The paper's tire: longitudinal characteristic, cx, dx and vN."""
    m, g = 400.0, 9.81
    return TireParameters(
        name="paper",
        source=SOURCE,
        # assumed: the static load of the quarter car on the hill (no load dependence)
        FzN=m * g * math.cos(math.radians(ALPHA_DEG)),
        dFx0=100_000.0,
        FxM=3200.0,
        sxM=0.1,
        FxS=3100.0,
        sxS=0.4,
        cx=180_000.0,
        dx=1500.0,
        # assumed: the paper's quarter car has no lateral dynamics; isotropic values
        cy=180_000.0,
        dy=1500.0,
        vN=0.05,
        r0=0.3,
        # assumed: a passenger-car tire width (the paper gives none); it enters the bore radius
        width=0.2,
        # -- bore torque (docs/model/bore.md), all assumed: the paper has no bore torque --
        # the patch length at FzN of the assumed vertical data of 'paper-vertical'
        # (cz1 = 190 kN/m: dzN = 20.9 mm, L = 2*sqrt(r0*dzN/2) = 0.1158 m)
        patch_length=0.116,
        # the rectangular-patch estimate (cy*L^2 + cx*b^2)/12 and (dy*L^2 + dx*b^2)/12
        # (docs/model/bore.md#torsion-estimate), to 3 digits
        c_psi=802.0,
        d_psi=6.68,
        assumed=("FzN", "cy", "dy", "width", "patch_length", "c_psi", "d_psi"),
    )


def quarter_car() -> QuarterCarParameters:
    """The paper's quarter car: m = 400 kg, Theta = 1.2 kg m^2, r = 0.3 m."""
    return QuarterCarParameters(m=400.0, Theta=1.2, r=0.3, g=9.81)

"""The engineer's guess: a full TMeasy set from a tire's size designation.

Rill showed that TMeasy's parameters, normalized by the nominal load, vary
so little between tires of one kind that a set can be estimated from the
size and the load index alone (G. Rill, "An Engineer's Guess on Tyre Model
Parameter Made Possible with TMeasy", 4th International Tyre Colloquium,
Guildford, 2015).  Project Chrono's ``ChTMeasyTire`` (release 8.0.0,
``GuessPassCar70Par`` and ``GuessTruck80Par`` in
``src/chrono_vehicle/wheeled_vehicle/tire/ChTMeasyTire.cpp``, Copyright (c)
2017 projectchrono.org, BSD-3-Clause, see ``sets/LICENSE-chrono``)
implements that estimate with one pattern of normalized values for
passenger-car tires (aspect ratio about 70 %) and one for truck tires (about
80 %).  :func:`guess_tire` follows Chrono 8's estimate, written in our own
words; the equations are in docs/model/guess.md.  Every value of the result
is assumed: the tire's ``assumed`` lists them all.
"""

from __future__ import annotations

import math

from ..errors import ParameterError
from .checks import require_range
from .io_chrono import DEFAULT_VN
from .parameters import TireParameters
from .tire_size import TireSize, parse_tire_size

#: Gravity [m/s^2] that turns the load index's mass into a force (Chrono's value).
GRAVITY = 9.81
#: Tire kinds :func:`guess_tire` knows.
KINDS = ("car", "truck")
#: Tire mass estimate [kg per kg of the load index's load] when none is given
#: (tmeasy-sym's own rough rule, neither Rill's nor Chrono's: about 9 kg for a
#: 205/55 R16 91, 60 kg for a 315/80 R22.5 156).
MASS_PER_LOAD = 0.015

#: Normalized characteristic per kind (Chrono 8): field -> value.  Forces are
#: per unit of the load they belong to (FzN for the plain name, 2*FzN for
#: ``_2``), slips are as they stand.
PATTERNS: dict[str, dict[str, float]] = {
    "car": {
        "dFx0": 18.6758, "FxM": 1.1205, "sxM": 0.17, "FxS": 0.8766, "sxS": 0.9,
        "dFx0_2": 20.1757, "FxM_2": 1.072, "sxM_2": 0.15, "FxS_2": 0.8245, "sxS_2": 0.95,
        "dFy0": 14.9858, "FyM": 1.0084, "syM": 0.18197, "FyS": 0.83941, "syS": 0.82534,
        "dFy0_2": 10.0505, "FyM_2": 0.90003, "syM_2": 0.24472, "FyS_2": 0.76782,
        "syS_2": 0.91309,
        "nL0": 0.178, "sy0": 0.19107, "syE": 0.82534,
        "nL0_2": 0.19, "sy0_2": 0.25695, "syE_2": 0.91309,
    },
    "truck": {
        "dFx0": 17.6866, "FxM": 0.88468, "sxM": 0.12, "FxS": 0.54397, "sxS": 0.9,
        "dFx0_2": 13.8046, "FxM_2": 0.7479, "sxM_2": 0.15, "FxS_2": 0.50365, "sxS_2": 0.95,
        "dFy0": 5.948, "FyM": 0.77253, "syM": 0.38786, "FyS": 0.71139, "syS": 0.82534,
        "dFy0_2": 5.506, "FyM_2": 0.73048, "syM_2": 0.38786, "FyS_2": 0.66823,
        "syS_2": 0.91309,
        "nL0": 0.178, "sy0": 0.40726, "syE": 0.82534,
        "nL0_2": 0.19, "sy0_2": 0.40726, "syE_2": 0.91309,
    },
}  # fmt: skip
_FORCES = ("dFx0", "FxM", "FxS", "dFy0", "FyM", "FyS")

#: Values of either kind (Chrono 8): friction the pattern belongs to, rolling
#: resistance, dynamic-radius weights, load cap per FzN, deflection at the
#: load index's load per section height, cx and cy per vertical stiffness.
COMMON = {
    "mu0": 0.8,
    "fR": 0.015,
    "rD_weight": 0.375,
    "rD_weight_2": 0.75,
    "Fz_cap_per_FzN": 3.5,
    "deflection_per_height": 0.16,
    "cx_per_cz": 0.9,
    "cy_per_cz": 0.8,
}


def guess_kind(size: TireSize) -> str:
    """``"truck"`` for a commercial designation, else ``"car"``.

    A designation is a truck's if it gives two load indices (single and dual
    mounting, ``156/150``), a half-inch rim (``R22.5``, ``R17.5``) or the
    light-truck ``C``.  (Chrono takes the kind from its file's "Vehicle
    Type" instead; the size says the same for the tires it is meant for.)
    """
    half_inch = round(size.rim_diameter / 0.0254 * 2) % 2 == 1
    truck = size.dual_load_index is not None or half_inch or size.light_truck
    return "truck" if truck else "car"


def guess_tire(
    spec: str,
    *,
    kind: str | None = None,
    mass: float | None = None,
    damping_ratio: float = 0.5,
    pressure_ratio: float = 1.0,
    vN: float = DEFAULT_VN,
) -> TireParameters:
    """A full TMeasy set from a size designation: the engineer's guess (Rill 2015, Chrono 8).

    With the load index's largest load ``FL`` [N] (ETRTO table * 9.81), the
    section height ``h`` = width * aspect ratio [m] and the rim diameter
    ``d`` [m] (docs/model/guess.md)::

        FzN = FL/2 * pressure_ratio**0.8        Fz_cap = 3.5*FzN
        r0 = h + d/2                             cz1 = cz2 = cz = FL/(0.16*h)
        cx = 0.9*cz    cy = 0.8*cz              dz = 2*zeta*sqrt(cz*m)
        dx = zeta*sqrt(cx*m)   dy = zeta*sqrt(cy*m)
        dF0, FM, FS = pattern * FzN (at FzN) and pattern * 2*FzN (at 2*FzN)
        sM, sS, nL0, sy0, syE = pattern;   mu0 = 0.8, fR = 0.015, lambda = 0.375, 0.75

    with ``zeta`` the damping ratio and ``m`` the tire mass.  The pattern is
    Chrono 8's ``GuessPassCar70Par`` (``kind="car"``) or ``GuessTruck80Par``
    (``"truck"``).  The speed symbol is read and checked but enters no value
    (neither Rill's estimate nor Chrono's uses it).

    Parameters
    ----------
    spec : str
        Size designation, e.g. ``"205/55 R16 91V"`` or ``"315/80 R22.5
        156/150L"`` (:func:`~tmeasy_sym.params.tire_size.parse_tire_size`;
        of two load indices the single-mounting one, the first, is used).
    kind : {"car", "truck"}, optional
        The pattern; None chooses by the designation (:func:`guess_kind`).
    mass : float, optional
        Tire mass [kg] in the damping estimates, in (0, 1000]; None:
        ``MASS_PER_LOAD`` * the load index's load [kg] (tmeasy-sym's own rough
        rule; Chrono takes the mass of its tire class).
    damping_ratio : float
        ``zeta`` [-] in (0, 2]; 0.5 is Chrono's default.
    pressure_ratio : float
        Inflation pressure in use / pressure the load index belongs to [-], in
        (0, 2]; 1 is Chrono's default.
    vN : float
        Fictitious velocity [m/s] of the modified slips, in (0, 100] (not part
        of the guess; the paper's 0.05 m/s, as for Chrono's files).

    Returns
    -------
    TireParameters
        The validated tire; ``assumed`` names every value it gives, ``source``
        says how they were made.

    Raises
    ------
    ParameterError
        A bad designation (the field is ``spec``), an unknown ``kind``, an
        option out of range; or the guessed set breaks a rule of the model
        (the message names the field: the published pattern is not repaired).
    """
    size = parse_tire_size(spec)
    if kind is None:
        kind = guess_kind(size)
    elif kind not in KINDS:
        raise ParameterError("kind", kind, f"must be one of {', '.join(KINDS)} or None")
    load_kg = size.max_load_kg
    if mass is None:
        mass = MASS_PER_LOAD * load_kg
    mass = require_range("mass", mass, 0.0, 1000.0, "kg", lo_open=True)
    zeta = require_range("damping_ratio", damping_ratio, 0.0, 2.0, lo_open=True)
    pressure = require_range("pressure_ratio", pressure_ratio, 0.0, 2.0, lo_open=True)
    values = _guessed_values(size, kind, load_kg * GRAVITY, mass, zeta, pressure)
    values["vN"] = vN
    what = "GuessPassCar70Par" if kind == "car" else "GuessTruck80Par"
    source = (
        f"engineer's guess from {size.text} (Rill 2015, as Project Chrono 8's {what}):"
        f" LI {size.load_index} = {load_kg:g} kg, tire mass {mass:g} kg,"
        f" damping ratio {zeta:g}, pressure ratio {pressure:g}; every value assumed"
    )
    return TireParameters(name=size.text, source=source, **values, assumed=tuple(values))


def _guessed_values(
    size: TireSize, kind: str, load: float, mass: float, zeta: float, pressure: float
) -> dict[str, float]:
    """Field -> value of the guess (docs/model/guess.md); ``load`` in N."""
    height = size.section_height
    FzN = 0.5 * load * pressure**0.8
    cz = load / (COMMON["deflection_per_height"] * height)
    cx, cy = COMMON["cx_per_cz"] * cz, COMMON["cy_per_cz"] * cz
    values = {
        "FzN": FzN,
        "Fz_cap": COMMON["Fz_cap_per_FzN"] * FzN,
        "r0": height + 0.5 * size.rim_diameter,
        "width": size.width,
        "cz1": cz,
        "cz2": cz,
        "dz": 2.0 * zeta * math.sqrt(cz * mass),
        "cx": cx,
        "cy": cy,
        "dx": zeta * math.sqrt(cx * mass),
        "dy": zeta * math.sqrt(cy * mass),
        "mu0": COMMON["mu0"],
        "fR": COMMON["fR"],
        "fR_2": COMMON["fR"],
        "rD_weight": COMMON["rD_weight"],
        "rD_weight_2": COMMON["rD_weight_2"],
    }
    for name, value in PATTERNS[kind].items():
        if name.removesuffix("_2") in _FORCES:
            value *= 2.0 * FzN if name.endswith("_2") else FzN
        values[name] = value
    return values

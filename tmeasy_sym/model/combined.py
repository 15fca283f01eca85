"""Normalized and generalized slip, combined characteristic, force split.

docs/model/slip.md, paper eqs. 3-6.  The functions take a
:class:`~tmeasy_sym.params.layout.TireValues`
(numbers or CasADi expressions by the paper's names) so that any parameter
can be symbolic; structure (load dependence, lateral data, shape) is fixed by
the :class:`~tmeasy_sym.params.parameters.TireParameters` it was made from.
"""

from __future__ import annotations

import casadi as ca

from ..laws.load import force_like_per_load, slip_like
from ..laws.smooth import direction_weights, smooth_norm
from ..params.layout import TireStructure, TireValues, tire_layout
from ..params.parameters import TireParameters
from .characteristic import global_derivative


def model_parameter_names(tire: TireParameters | TireStructure) -> tuple[str, ...]:
    """Numeric model values of ``tire`` in vector order (``None`` fields left out)."""
    return tire_layout(tire).names


def characteristic_per_load(tv: TireValues, axis: str, q):
    """(dF0/q, FM/q, sM, FS/q, sS) of one axis at load ratio ``q`` (docs/model/load.md).

    Force-like values are divided by q (see :func:`load.force_like_per_load`):
    the combined force is later multiplied by q.  Without load dependence the
    values are constant, and q = 1 is used by the caller.

    With ``repair="chrono"`` under the paper's convention dF0 is raised to
    2*FM/sM here, per axis and before hx; under ``convention="chrono8"``
    the values stay as they are (hx is computed from them, as Chrono does)
    and :func:`generalized_characteristic` repairs the combined dF0.

    Road friction (section 10): FM, sM, FS and sS are multiplied by
    ``mu/mu0`` and dF0 is kept, as Chrono 8's ``ChTMeasyTire`` does
    (``muscale = mu_road/mu_0`` on fm, sm, fs, ss of the combined
    characteristic; "dfx0 does not vary with road friction").  The rules of
    the characteristic (sM < sS, FS <= FM, dF0 >= 2*FM/sM) are invariant
    under this scaling, and so are hx and hy (every term of
    :func:`normalizing_factors` is a ratio of two values scaled alike).
    """
    tire = tv.structure
    if axis == "y" and not tire.has_axis("y"):
        axis = "x"  # isotropic tire: lateral characteristic = longitudinal one
    names = TireParameters.characteristic_names(axis)
    if tire.load_dependent:
        twins = TireParameters.characteristic_names(axis, "_2")
        out = []
        for i, (n1, n2) in enumerate(zip(names, twins, strict=True)):
            law = slip_like if i in (2, 4) else force_like_per_load
            out.append(law(tv[n1], tv[n2], q))
    else:
        out = [tv[n] for n in names]
    dF0, FM, sM, FS, sS = out
    k = tv["mu"] / tv["mu0"]
    FM, sM, FS, sS = k * FM, k * sM, k * FS, k * sS
    if tire.repair == "chrono" and not tire.chrono8:
        dF0 = ca.fmax(dF0, 2.0 * FM / sM)
    return dF0, FM, sM, FS, sS


def characteristic_on_road(
    tire: TireParameters, axis: str, Fz: float
) -> tuple[float, float, float, float, float]:
    """Numeric (dF0, FM, sM, FS, sS) of one axis at load ``Fz`` [N] on the road ``tire.mu``.

    :meth:`TireParameters.characteristic_at` (the data, at ``mu0``) with FM,
    sM, FS and sS multiplied by mu/mu0, as :func:`characteristic_per_load`
    does symbolically.
    """
    dF0, FM, sM, FS, sS = tire.characteristic_at(axis, Fz)
    k = tire.mu / tire.mu0
    return dF0, k * FM, k * sM, k * FS, k * sS


def normalizing_factors(char_x, char_y):
    """Normalizing factors hx, hy (docs/model/slip.md#normalizing-factors); hx + hy = 2.

    Parameters
    ----------
    char_x, char_y : tuple
        (dF0, FM, sM, FS, sS) of the longitudinal and lateral characteristic.
    """
    dFx0, FxM, sxM, _, _ = char_x
    dFy0, FyM, syM, _, _ = char_y
    ratio_x, ratio_y = FxM / dFx0, FyM / dFy0
    hx = sxM / (sxM + syM) + ratio_x / (ratio_x + ratio_y)
    hy = syM / (sxM + syM) + ratio_y / (ratio_x + ratio_y)
    return hx, hy


def combined_parameters(char_x, char_y, hx, hy, cos2, sin2):
    """Characteristic in the direction phi: (dF0, FM, sM, FS, sS) (docs/model/slip.md)."""
    dFx0, FxM, sxM, FxS, sxS = char_x
    dFy0, FyM, syM, FyS, syS = char_y

    def comb(a, b):
        return ca.sqrt(a * a * cos2 + b * b * sin2)

    return (
        comb(dFx0 * hx, dFy0 * hy),
        comb(FxM, FyM),
        comb(sxM / hx, syM / hy),
        comb(FxS, FyS),
        comb(sxS / hx, syS / hy),
    )


def generalized_characteristic(tv: TireValues, sxN, syN, q, s=None):
    """Generalized slip s and global derivative f = F/s at (sxN, syN) [N].

    ``s`` replaces the generalized slip where another slip joins it (the
    bore torque's sqrt(sxN^2 + syN^2 + sB^2)); the direction of (sxN, syN)
    still weights the characteristic.

    The force-like values are per unit load ratio; the returned f is
    multiplied by q.  For an isotropic tire (no lateral data) the
    longitudinal characteristic is used in every direction.

    Under ``convention="chrono8"`` the combined dF0 is repaired as Chrono
    does (:func:`chrono_repair`) and the transition is the parabolic one.

    Returns
    -------
    s : generalized slip [-] (smoothed inside ``eps_s``, see :mod:`smooth`)
    f : global derivative F(s)/s [N]
    """
    tire = tv.structure
    if s is None:
        s = smooth_norm(sxN, syN, tire.eps_s)
    char_x = characteristic_per_load(tv, "x", q)
    if tire.has_axis("y"):
        char_y = characteristic_per_load(tv, "y", q)
        hx, hy = normalizing_factors(char_x, char_y)
        cos2, sin2 = direction_weights(sxN, syN, tire.eps_s)
        char = combined_parameters(char_x, char_y, hx, hy, cos2, sin2)
    else:
        char = char_x
    if tire.chrono8:
        char = chrono_repair(char)
    return s, q * global_derivative(s, *char, shape=tire.transition)


def chrono_repair(char):
    """Chrono 8's repair of a (combined) characteristic: dF0 raised to 2*FM/sM where smaller.

    ``ChTMeasyTire::tmxy_combined`` applies it to the characteristic of the
    current direction, after hx (computed from the data as they are); the
    force-like values may be per unit load (the ratio FM/sM is the same).
    """
    dF0, FM, sM, FS, sS = char
    return ca.fmax(dF0, 2.0 * FM / sM), FM, sM, FS, sS


def normalizing_factors_of(tv: TireValues, q):
    """hx, hy of a tire at load ratio q (1, 1 for an isotropic tire)."""
    if not tv.structure.has_axis("y"):
        return 1.0, 1.0
    return normalizing_factors(
        characteristic_per_load(tv, "x", q), characteristic_per_load(tv, "y", q)
    )


def capped_load(tv: TireValues, Fz):
    """The load the characteristic sees [N]: max(Fz, 0), and at most ``Fz_cap`` if given.

    The cap (Chrono's ``pn_max``, 3.5*FzN in its files) keeps the quadratic
    load dependence from extrapolating far beyond the data; like ``fmin`` it
    has a kink at the cap.  Without ``Fz_cap`` only tension is cut off.
    """
    load = ca.fmax(Fz, 0.0)
    if "Fz_cap" in tv.values:
        load = ca.fmin(load, tv["Fz_cap"])
    return load


def load_ratio(tv: TireValues, Fz):
    """q = Fz/FzN with no tension (Fz < 0 counts as 0) and the optional cap
    (:func:`capped_load`); 1 without load dependence."""
    if not tv.structure.load_dependent:
        return 1.0
    return capped_load(tv, Fz) / tv["FzN"]


def steady_state_forces(tv: TireValues, sxN, syN, Fz):
    """Steady-state forces Fx = f*sxN, Fy = f*syN (eq. 6) [N].

    Parameters
    ----------
    sxN, syN : modified normalized slips [-] (eqs. 4, 5)
    Fz : wheel load [N]
    """
    _, f = generalized_characteristic(tv, sxN, syN, load_ratio(tv, Fz))
    return f * sxN, f * syN

"""The TMeasy side of a fit: the fitted names, the template tire, the point Function.

One SX Function ``tmeasy_fit_point(sx, sy, Fz, gamma, p) -> (Fx, Fy, Mz)``
gives the steady-state forces and aligning torque of the tire at the
physical slips (sxN = sx/hx, syN = sy/hy with hx, hy of the current values,
docs/model/slip.md), rolling forward fast (vN negligible).  The rules of the
characteristic are written as constraint expressions of the values at a grid
of loads (:func:`rule_expressions`), so IPOPT keeps them rather than a repair.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

from ..cache import keyed_cache
from ..model.characteristic import transition_margin
from ..model.combined import (
    characteristic_per_load,
    combined_parameters,
    load_ratio,
    normalizing_factors,
    normalizing_factors_of,
)
from ..model.moments import steady_moments, trail_values
from ..params.layout import TireValues, tire_layout
from ..params.parameters import TireParameters

#: Characteristic names fitted per axis and load.
CHARACTERISTIC = tuple(
    n + s for axis in "xy" for s in ("", "_2") for n in TireParameters.characteristic_names(axis)
)
TRAIL = ("nL0", "sy0", "syE", "nL0_2", "sy0_2", "syE_2")
RADIUS = ("rD_weight", "rD_weight_2")
#: Relative margin of the strict rules (sM < sS, dF0 sM > 2 FM) at the optimum.
MARGIN = 1e-4
#: Loads per unit of the validated range at which the rules are constraints.
RULE_LOADS = 41


def fitted_names(with_trail: bool, with_radius: bool) -> tuple[str, ...]:
    """The fields a fit determines, in vector order."""
    return CHARACTERISTIC + (TRAIL if with_trail else ()) + (RADIUS if with_radius else ())


def scaled_values(template: TireParameters, names, z, p=None) -> tuple[TireValues, np.ndarray]:
    """The values of ``template`` with ``names`` set to ``z`` times their template
    entries (``z`` symbolic), and the template's full vector ``p0``.  With a symbolic
    ``p`` (the size of ``p0``) the values are those of ``p`` instead of the template's
    numbers (the structure is still the template's)."""
    layout = tire_layout(template)
    p0 = layout.pack(tire=template)
    base = ca.SX(p0) if p is None else p
    p = ca.SX(base)
    for i, name in enumerate(names):
        p[layout.index(name)] = z[i] * base[layout.index(name)]
    return TireValues.from_vector(template, p), p0


def point_function(
    template: TireParameters, names: tuple[str, ...]
) -> tuple[ca.Function, np.ndarray]:
    """``(sx, sy, Fz, gamma, z, p0) -> (Fx, Fy, Mz)`` and the full vector ``p0`` of ``template``.

    ``z`` holds the fitted values divided by their entries in ``p0`` (scaled
    to 1 at the template), the other entries of ``p`` are ``p0``'s.  ``p0`` is
    an input, not numbers of the Function: one Function (and one compiled
    kernel, :mod:`.kernels`) serves every template of the structure and names.
    """
    z = ca.SX.sym("z", len(names))
    sx, sy, Fz, gamma = (ca.SX.sym(n) for n in ("sx", "sy", "Fz", "gamma"))
    P = ca.SX.sym("p0", tire_layout(template).size)
    tv, p0 = scaled_values(template, names, z, P)
    hx, hy = normalizing_factors_of(tv, load_ratio(tv, Fz))
    out = steady_moments(tv, sx / hx, sy / hy, Fz, gamma)
    Fy = out["Fy"] + out["Fy_camber"]
    f = ca.Function(
        "tmeasy_fit_point",
        [sx, sy, Fz, gamma, z, P],
        [out["Fx"], Fy, out["Mz"]],
        ["sx", "sy", "Fz", "gamma", "z", "p0"],
        ["Fx", "Fy", "Mz"],
    )
    return f, p0


#: Directions phi in [0, 90 deg] of the normalized slip at which a held transition is held.
DIRECTIONS = 31
_PHI = np.linspace(0.0, 0.5 * np.pi, DIRECTIONS)


def transition_margins(template: TireParameters, names, z, Fz) -> list:
    """:func:`~tmeasy_sym.model.characteristic.transition_margin` of the combined
    characteristic at the load ``Fz`` [N] in DIRECTIONS directions of the normalized
    slip, from the x axis (first) to the y axis (last), as expressions of the symbolic
    ``z`` (built once per template, names and load: :data:`_BUILT`)."""
    key = ("margins", template, tuple(names), float(Fz))

    def build():
        zs = ca.SX.sym("z", len(names))
        return ca.Function("fit_margins", [zs], [ca.vertcat(*_margins(template, names, zs, Fz))])

    return ca.vertsplit(_BUILT.get(key, build)(z))


#: The rules' and margins' Functions of ``z`` by (kind, template, names, loads): the
#: solves of one fit (its held transitions, :func:`tmeasy_sym.fit.fit.fit_tire`) share
#: them instead of writing the same expressions out again.
_BUILT = keyed_cache("fit rule expressions", maxsize=32)


def _margins(template: TireParameters, names, z, Fz) -> list:
    # one direction's margin written out once (cos^2 and sin^2 as symbols), then called
    # in each direction (see _rules)
    tv, _ = scaled_values(template, names, z)
    q = Fz / template.FzN
    char_x, char_y = characteristic_per_load(tv, "x", q), characteristic_per_load(tv, "y", q)
    hx, hy = normalizing_factors(char_x, char_y)
    c2, s2 = ca.SX.sym("cos2"), ca.SX.sym("sin2")
    margin = transition_margin(*combined_parameters(char_x, char_y, hx, hy, c2, s2))
    in_direction = ca.Function("fit_margin", [z, c2, s2], [margin])
    return [
        in_direction(z, c * c, s * s)
        for c, s in zip(np.cos(_PHI).tolist(), np.sin(_PHI).tolist(), strict=True)
    ]


def branch_rules(template: TireParameters, names, z, loads, sides) -> list:
    """Constraints g >= 0 that hold the transition on one side of its switch in every
    direction (:func:`transition_margins`) at each of ``loads``.

    ``sides``: per load +1 (the two parabolas) or -1 (the cubic fallback), numbers or
    a symbol (the NLP's parameters: one NLP for either side); the expressions are
    side*margin, bounded below by MARGIN as the rules are.  Their labels:
    :func:`branch_labels`.
    """
    g = []
    for k, Fz in enumerate(loads):
        g += [sides[k] * m for m in transition_margins(template, names, z, Fz)]
    return g


def branch_labels(loads, sides) -> list[str]:
    """The labels of :func:`branch_rules` at the numeric ``sides``."""
    labels = []
    for Fz, side in zip(loads, sides, strict=True):
        shape = "the two parabolas join before sS" if side > 0 else "the cubic fallback"
        labels += [
            f"transition: {shape} at Fz = {Fz:.6g} N, phi = {a:.3g} deg" for a in np.degrees(_PHI)
        ]
    return labels


def rule_expressions(template: TireParameters, names, z, loads) -> tuple[list, list[str]]:
    """Constraint expressions g >= 0 of the rules at each of ``loads`` [N], with labels.

    Per axis: dF0, FM, sM, FS, sS > 0 (as ratios to their template values),
    sS/sM - 1, 1 - FS/FM, dF0 sM/(2 FM) - 1 (each >= MARGIN); the trail:
    nL0 > 0, sy0 > 0, syE/sy0 - 1; the radius weight in [0, 1].  Built once per
    template, names and loads (:data:`_BUILT`).
    """
    key = ("rules", template, tuple(names), tuple(float(Fz) for Fz in loads))

    def build():
        zs = ca.SX.sym("z", len(names))
        g, labels = _rules(template, names, zs, loads)
        return ca.Function("fit_rules", [zs], [ca.vertcat(*g)]), tuple(labels)

    F, labels = _BUILT.get(key, build)
    return ca.vertsplit(F(z)), list(labels)


def _rules(template: TireParameters, names, z, loads) -> tuple[list, list[str]]:
    # one load's rules written out once, with the load, its ratio and the template's
    # values there as symbols, then called at each load (each SX operation written from
    # Python costs tens of microseconds; a call writes the load's out in C++)
    tv, _ = scaled_values(template, names, z)
    axes = "xy" if "dFx0" in names else ""
    Fz_s, q_s = ca.SX.sym("Fz"), ca.SX.sym("q")
    ref_s = ca.SX.sym("ref", 5 * len(axes))
    one = []
    for k, axis in enumerate(axes):
        dF0, FM, sM, FS, sS = characteristic_per_load(tv, axis, q_s)
        values = (dF0 * q_s, FM * q_s, sM, FS * q_s, sS)
        one += [value / ref_s[5 * k + i] for i, value in enumerate(values)]
        one += [sS / sM - 1.0, 1.0 - FS / FM, dF0 * sM / (2.0 * FM) - 1.0]
    if "nL0" in names:
        nL0, sy0, syE = trail_values(tv, Fz_s)
        one += [nL0 / template.nL0, sy0 / template.sy0, syE / sy0 - 1.0]
    at_load = ca.Function("fit_load_rules", [z, Fz_s, q_s, ref_s], [ca.vertcat(*one)])
    rules = []  # one load's labels
    for axis in axes:
        n = TireParameters.characteristic_names(axis)
        rules += [f"{label} > 0" for label in n]
        rules += [f"{n[2]} < {n[4]}", f"{n[3]} <= {n[1]}", f"{n[0]} >= 2*{n[1]}/{n[2]}"]
    if "nL0" in names:
        rules += ["nL0 > 0", "sy0 > 0", "sy0 < syE"]
    g, labels = [], []
    for Fz in loads if one else ():
        ref = [r for axis in axes for r in template.characteristic_at(axis, Fz, repaired=False)]
        g += ca.vertsplit(at_load(z, Fz, Fz / template.FzN, ref))
        labels += [f"{rule} at Fz = {Fz:.6g} N" for rule in rules]
    if "rD_weight" in names:
        w1, w2 = tv["rD_weight"], tv["rD_weight_2"]
        for q in (0.0, max(loads) / template.FzN):
            w = w1 + (w2 - w1) * (q - 1.0)
            g += [w, 1.0 - w]
            labels += [f"rD_weight >= 0 at q = {q:g}", f"rD_weight <= 1 at q = {q:g}"]
    return g, labels


def with_values(template: TireParameters, names, values) -> TireParameters:
    """The template with the fitted ``values`` (validated by TireParameters)."""
    return dataclasses.replace(
        template, **{n: float(v) for n, v in zip(names, values, strict=True)}
    )

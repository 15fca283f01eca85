"""The Markdown text of the study report, with the answers as numbers."""

from __future__ import annotations

import math

import numpy as np

#: Hill outputs whose elasticities the report tabulates.
HILL_TABLE = (
    "creep_velocity_mm_s",
    "stop_position_m",
    "oscillation_frequency_hz",
    "linearized_frequency_hz",
    "damping_ratio",
    "hold_force_N_at_90s",
)


def _table(header, rows) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return [*lines, ""]


def _g(x, digits: int = 4) -> str:
    return "n/a" if x is None or not math.isfinite(x) else f"{x:.{digits}g}"


def _e(x: float) -> str:
    """An elasticity; below 1e-9 (integration noise of an exact zero) it is 0."""
    return "0" if abs(x) < 1e-9 else f"{x:.3g}"


def _d(x: float, elasticity: float) -> str:
    """A derivative or elasticity in the ranking; 0 where the elasticity is below 1e-12."""
    return "0" if abs(elasticity) < 1e-12 else f"{x:.4e}"


def _creep_section(tire, sweep_vn, limit, hill) -> tuple[list[str], dict]:
    c = sweep_vn.columns
    rows = [
        [
            _g(v),
            _g(c["creep_velocity_mm_s"][i]),
            _g(c["predicted_creep_velocity_mm_s"][i]),
            _g(c["standstill_time_constant_s"][i]),
            _g(1.0 / c["decay_rate_1_s"][i], 3),
        ]
        for i, v in enumerate(sweep_vn.values)
    ]
    per_vn = float(np.median(c["creep_velocity_mm_s"] / sweep_vn.values))
    creep = hill.outputs["creep_velocity_mm_s"]
    answers = {
        "creep_velocity_mm_s_at_paper_vN": creep.value,
        "creep_elasticity_vN": creep.elasticities["vN"],
        "creep_velocity_mm_s_per_m_s_of_vN": per_vn,
        "creep_limit_mm_s": limit.limit_mm_s,
        "largest_vN_for_creep_limit_m_s": limit.vN,
        "closed_form_vN_for_creep_limit_m_s": limit.closed_form_vN,
    }
    text = [
        "## 1. Creep on the hill and vN",
        "",
        f"Held on the 15 degree hill, the car creeps downhill. At the paper's vN = "
        f"{_g(tire.vN)} m/s it creeps at **{_g(creep.value)} mm/s** "
        f"(mean between 10 s and 90 s; {_g(60 * creep.value)} mm per minute).",
        "",
        f"The creep is proportional to vN: its elasticity is "
        f"{_g(creep.elasticities['vN'], 5)} (forward sensitivities), and the creep balance "
        f"W = m g sin(alpha) = F(s*) gives a creep slip s* that does not depend on vN or cx, "
        f"so creep = 1000 * vN * s* = **{_g(per_vn)} mm/s per m/s of vN**. "
        "Table (sweep, simulated against the creep balance):",
        "",
        *_table(
            ["vN [m/s]", "creep [mm/s]", "creep balance [mm/s]", "Tx [s]", "1/decay [s]"],
            rows,
        ),
        f"**The largest vN that keeps the creep under {_g(limit.limit_mm_s)} mm/s "
        f"({_g(60 * limit.limit_mm_s)} mm per minute) is vN = {limit.vN:.4e} m/s** "
        f"(Newton on the simulated creep with its forward-sensitivity derivative, "
        f"{limit.iterations} iterations; the creep balance alone gives "
        f"{limit.closed_form_vN:.4e} m/s). That is "
        f"{_g(tire.vN / limit.vN, 3)} times smaller than the paper's vN.",
        "",
        "A small vN lengthens the stand-still time constant Tx = dx/cx + dF0/(vN cx) "
        "(paper eq. 25) in proportion to 1/vN, but not the decay of the hold oscillation: "
        "its decay time 1/(-Re lambda) stays near 0.6 s because the tire damping dx, "
        "not the slip, damps the car's motion (the slip part of the decay rate is "
        "1/(2 Tx*), see studies/analytic.py).",
        "",
    ]
    if "stopping_distance_m" in c:
        d = c["stopping_distance_m"]
        answers["stopping_distance_change_over_vN_sweep_mm"] = 1e3 * float(d[-1] - d[0])
        text += [
            f"Over the whole vN range the optimal stopping distance from 20 m/s changes by "
            f"only {1e3 * abs(d[-1] - d[0]):.2f} mm ({_g(d[0], 7)} m at vN = "
            f"{_g(sweep_vn.values[0])} m/s, {_g(d[-1], 7)} m at {_g(sweep_vn.values[-1])} m/s): "
            "vN is a stand-still parameter.",
            "",
        ]
    return text, answers


def _cx_section(sweep_cx, hill) -> tuple[list[str], dict]:
    c = sweep_cx.columns
    has_d = "stopping_distance_m" in c
    rows = []
    for i, v in enumerate(sweep_cx.values):
        row = [
            _g(v / 1e3),
            _g(c["oscillation_frequency_hz"][i]),
            _g(c["linearized_frequency_hz"][i]),
        ]
        row += [_g(c["sticking_frequency_hz"][i]), _g(c["damping_ratio"][i], 3)]
        row += [_g(c["decay_rate_1_s"][i], 4)]
        row += [_g(c["stopping_distance_m"][i], 6)] if has_d else []
        rows.append(row)
    header = ["cx [kN/m]", "f simulated [Hz]", "f linearized [Hz]", "sqrt(cx/m)/2pi [Hz]"]
    header += ["damping ratio", "decay rate [1/s]"] + (["stopping distance [m]"] if has_d else [])
    e = {k: hill.outputs[k].elasticities["cx"] for k in HILL_TABLE}
    first, last = 0, len(sweep_cx.values) - 1
    answers = {
        "frequency_hz_at_cx_min": c["oscillation_frequency_hz"][first],
        "frequency_hz_at_cx_max": c["oscillation_frequency_hz"][last],
        "damping_ratio_at_cx_min": c["damping_ratio"][first],
        "damping_ratio_at_cx_max": c["damping_ratio"][last],
        "frequency_elasticity_cx": e["oscillation_frequency_hz"],
        "damping_ratio_elasticity_cx": e["damping_ratio"],
    }
    if has_d:
        answers["stopping_distance_m_at_cx_min"] = c["stopping_distance_m"][first]
        answers["stopping_distance_m_at_cx_max"] = c["stopping_distance_m"][last]
    text = [
        "## 2. cx, the hold oscillation and optimal braking",
        "",
        f"From cx = {_g(sweep_cx.values[first] / 1e3)} to {_g(sweep_cx.values[last] / 1e3)} kN/m "
        f"the hold oscillation's frequency rises from {_g(answers['frequency_hz_at_cx_min'])} to "
        f"{_g(answers['frequency_hz_at_cx_max'])} Hz (elasticity "
        f"{_g(e['oscillation_frequency_hz'], 3)} at the paper's cx, close to the 1/2 of "
        f"sqrt(cx/m)), and its damping ratio falls from "
        f"{_g(answers['damping_ratio_at_cx_min'], 3)} to "
        f"{_g(answers['damping_ratio_at_cx_max'], 3)} "
        f"(elasticity {_g(e['damping_ratio'], 3)}): the decay rate -Re lambda, set mostly by "
        "dx/(2 m), hardly changes, so a stiffer tire rings more periods before it settles. "
        "The simulated frequency (from the Fx crossings) is a few per cent above the "
        "linearized one: the first, large swings of the patch are stiffer than the creep state.",
        "",
        *_table(header, rows),
    ]
    if has_d:
        change = (
            answers["stopping_distance_m_at_cx_max"] - answers["stopping_distance_m_at_cx_min"]
        )
        text += [
            f"**The optimal stopping distance** from 20 m/s falls from "
            f"{_g(answers['stopping_distance_m_at_cx_min'], 6)} m to "
            f"{_g(answers['stopping_distance_m_at_cx_max'], 6)} m over this range "
            f"({change * 100:.1f} cm): a stiffer tire builds its force up sooner; the "
            "elasticity at the paper's cx is in section 3.",
            "",
        ]
    return text, answers


def _ranking_section(ranking, braking_error, braking_options) -> tuple[list[str], dict]:
    if ranking is None:
        return [
            "## 3. Parameters ranked by the elasticity of the optimal stopping distance",
            "",
            f"Not computed: the braking OCP was not usable ({braking_error}).",
            "",
        ], {}
    out = ranking.outputs["stopping_distance_m"]
    order = sorted(out.elasticities, key=lambda n: -abs(out.elasticities[n]))
    rows = []
    for n in order:
        e_n = out.elasticities[n]
        rows.append([n, _g(ranking.parameters[n]), _d(out.derivatives[n], e_n), _d(e_n, e_n)])
    v0 = braking_options.get("v0", 20.0)
    ocp_distance = ranking.stats.get("ocp_distance_m", math.nan)
    e = out.elasticities
    text = [
        "## 3. Parameters ranked by the elasticity of the optimal stopping distance",
        "",
        f"Minimum-distance braking from {_g(v0)} m/s on a flat road (ocp package): optimal "
        f"stopping distance **{_g(out.value, 6)} m** (the ocp's optimum with its control "
        f"penalty: {_g(ocp_distance, 6)} m). Elasticities (p/d)(dd/dp) by the post-optimal "
        "cost sensitivity -lam_p of the penalty-free NLP (envelope theorem), checked against "
        "warm-started re-solves in the tests:",
        "",
        *_table(["parameter", "value", "d(distance)/dp", "elasticity"], rows),
        f"The point mass d = m v0^2/(2 FxM) has elasticities +1 in m and -1 in FxM; the "
        f"optimum has {_g(e['m'], 3)} and {_g(e['FxM'], 3)}. The sliding force FxS follows "
        f"({_g(e['FxS'], 2)}): in its onset window the optimum drives the slip past sxS to "
        "build the tire force up faster. vN hardly matters for braking "
        f"({_g(e['vN'], 2)}); a stiffer tire (cx, {_g(e['cx'], 2)}) stops a little shorter, "
        "because the deflection that carries the force builds up sooner. Parameters of the "
        "lateral, vertical and rolling-radius model and the brake's dN do not enter this "
        "maneuver (0).",
        "",
    ]
    top = {f"braking_elasticity_{n}": out.elasticities[n] for n in order[:5]}
    return text, {"stopping_distance_m": out.value, "braking_ranking": order, **top}


def _hill_section(hill) -> list[str]:
    names = sorted(
        hill.parameters, key=lambda n: -abs(hill.outputs["stop_position_m"].elasticities[n])
    )
    rows = [
        [n, *(_e(hill.outputs[k].elasticities[n]) for k in HILL_TABLE)]
        for n in names
        if any(abs(hill.outputs[k].elasticities[n]) > 1e-9 for k in HILL_TABLE)
    ]
    return [
        "## 4. Elasticities of the hill outputs at the paper's values",
        "",
        "IDAS forward sensitivities through the chained phase integrators (event times by "
        "the implicit function theorem); parameters with no effect are left out.",
        "",
        *_table(["parameter", *HILL_TABLE], rows),
    ]


def _version() -> str:
    import tmeasy_sym

    return tmeasy_sym.__version__


def markdown(*, tire, car, hill, sweeps, limit, ranking, braking_error, braking_options):
    """The report's Markdown text and the answers as a flat dict of numbers."""
    creep_text, creep = _creep_section(tire, sweeps["vN"], limit, hill)
    cx_text, cx = _cx_section(sweeps["cx"], hill)
    rank_text, rank = _ranking_section(ranking, braking_error, braking_options)
    head = [
        "# How vN and cx shape holding, creep and optimal braking",
        "",
        f"Tire `{tire.name}`, quarter car m = {_g(car.m)} kg; the paper's Fig. 5 maneuver on "
        "the 15 degree hill (tmeasy_sym.sim.hill) and minimum-distance braking (ocp). Figures: "
        "`sweep_vN.png`, `sweep_cx.png`; tables: `sweep_*.csv`, `sweep_*.json`, "
        f"`sensitivities_*.json`. Written by `tmeasy study` (tmeasy-sym {_version()}).",
        "",
    ]
    text = [*head, *creep_text, *cx_text, *rank_text, *_hill_section(hill)]
    return "\n".join(text), {**creep, **cx, **rank}

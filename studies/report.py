"""The vN and cx study: sweeps, sensitivities, figures and a Markdown report.

:func:`write_study` runs

1. the hill sensitivities at the given values for every tire and car model
   value (one forward-sensitivity run with all directions);
2. the vN sweep (0.001 to 1 m/s, log spaced) and the cx sweep (50 to
   500 kN/m), with the optimal stopping distance when the OCP is available;
3. the largest vN that keeps the creep under 1/60 mm/s (1 mm per minute);
4. the elasticities of the optimal stopping distance for every parameter;

and writes CSV, JSON, PNG and ``report.md`` to the output directory.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from tmeasy_sym.errors import SolverError
from tmeasy_sym.files import atomic_folder
from tmeasy_sym.sim.hill import hill_scenario

from .creep_limit import creep_limit
from .hill_sensitivity import hill_sensitivities
from .options import model_names
from .report_text import markdown
from .sweep import CX_VALUES, VN_VALUES, sweep

#: Creep limit of the study [mm/s]: 1 mm per minute.
CREEP_LIMIT_MM_S = 1.0 / 60.0


def braking_hook(options):
    """The braking sweep callable, or None (with the reason) if the OCP is unusable."""
    try:
        from .braking import braking_problem
        from .braking_sweep import braking_sweep

        problem = braking_problem(**options)
    except (ImportError, SolverError) as err:
        return None, str(err)

    def braking(points, parameter, progress):
        return braking_sweep(points, parameter, problem=problem, progress=progress)

    return braking, ""


def _braking_ranking(tire, car, options):
    """Elasticities of the optimal stopping distance, or (None, reason)."""
    try:
        from .braking import braking_problem, braking_sensitivities

        result = braking_sensitivities(
            tire=tire, car=car, problem=braking_problem(**options), parameters=model_names(tire)
        )
    except (ImportError, SolverError) as err:
        return None, str(err)
    return result, ""


def _sweeps(out, tire, car, scenario, braking, quick, progress):
    vn = VN_VALUES[::3] if quick else VN_VALUES
    cx = CX_VALUES[::3] if quick else CX_VALUES
    results = {}
    for name, values in (("vN", vn), ("cx", cx)):
        try:
            result = sweep(
                name,
                values,
                tire=tire,
                car=car,
                scenario=scenario,
                braking=braking,
                progress=progress,
            )
        except SolverError as err:  # braking failed inside the sweep: keep the hill part
            print(f"tmeasy study: braking left out of the {name} sweep: {err}", file=sys.stderr)
            result = sweep(name, values, tire=tire, car=car, scenario=scenario, progress=progress)
        result.write_csv(out / f"sweep_{name}.csv")
        result.write_json(out / f"sweep_{name}.json")
        results[name] = result
    return results


def write_study(
    out,
    *,
    tire,
    car,
    scenario=None,
    braking_options: dict | None = None,
    quick: bool = False,
    progress: bool = True,
) -> dict:
    """Run the study and write its files to ``out`` (created if missing).

    Parameters
    ----------
    out : str or Path
        Output directory (created with its parents; filled atomically: the
        files are written into a temporary sibling folder that replaces it,
        other files in it are kept).
    tire, car : parameters
    scenario : Scenario, optional
        The hill maneuver (default :func:`tmeasy_sym.sim.hill.hill_scenario`).
    braking_options : dict, optional
        Fields of the braking problem (default 20 m/s on a flat road).
    quick : bool
        Every third sweep value only.
    progress : bool
        tqdm progress bars.

    Returns
    -------
    dict with the answers (numbers) and the paths written.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    scenario = scenario or hill_scenario()
    braking_options = braking_options or {}
    # Every file is written into a temporary sibling folder that replaces
    # ``out`` at the end: an interrupted study leaves the old report intact.
    with atomic_folder(out) as temp:
        answers = _write_files(temp, tire, car, scenario, braking_options, quick, progress)
        files = sorted(p.name for p in temp.iterdir())
    return {"report": str(out / "report.md"), "files": files, **_clean(answers)}


def _write_files(out: Path, tire, car, scenario, braking_options, quick, progress) -> dict:
    """Run the study and write its files into the folder ``out``; returns the answers."""
    from .plots import plot_sweep

    hill = hill_sensitivities(tire=tire, car=car, scenario=scenario, parameters=model_names(tire))
    braking, braking_error = braking_hook(braking_options)
    sweeps = _sweeps(out, tire, car, scenario, braking, quick, progress)
    plot_sweep(sweeps["vN"], out / "sweep_vN.png", threshold_mm_s=CREEP_LIMIT_MM_S)
    plot_sweep(sweeps["cx"], out / "sweep_cx.png")
    limit = creep_limit(tire, car, limit_mm_s=CREEP_LIMIT_MM_S, scenario=scenario)
    ranking, ranking_error = _braking_ranking(tire, car, braking_options)
    text, answers = markdown(
        tire=tire,
        car=car,
        hill=hill,
        sweeps=sweeps,
        limit=limit,
        ranking=ranking,
        braking_error=braking_error or ranking_error,
        braking_options=braking_options,
    )
    (out / "report.md").write_text(text)
    (out / "sensitivities_hill.json").write_text(json.dumps(hill.as_dict(), indent=1))
    if ranking is not None:
        (out / "sensitivities_braking.json").write_text(json.dumps(ranking.as_dict(), indent=1))
    return answers


def _clean(answers: dict) -> dict:
    return {
        k: (float(v) if isinstance(v, (float, np.floating)) else v) for k, v in answers.items()
    }

"""The study's report in its directory: ``report.md``, ``indices.json`` and one
bar chart per output (matplotlib's Figure API, no pyplot), all written
atomically."""

from __future__ import annotations

import json
import math
from pathlib import Path

from tmeasy_sym.files import atomic_path, atomic_write
from tmeasy_sym.sim.results import jsonable

from .methods import KEYS, RANK_KEY, ranking
from .outputs import UNITS

#: Bars of each method: (index, its confidence half-width).
BARS = {
    "morris": (("mu_star", "mu_star_conf"),),
    "sobol": (("S1", "S1_conf"), ("ST", "ST_conf")),
    "dgsm": (("dgsm", "dgsm_conf"),),
}
#: The x label of each method's chart ({unit}: the output's unit, from its name).
_XLABEL = {
    "morris": "mu* [{unit}]",
    "sobol": "index [-]",
    "dgsm": "bound on ST [-]",
}
_TITLE = {
    "morris": "Morris: mean absolute elementary effect mu* (95 % bootstrap interval)",
    "sobol": "Sobol: first-order S1 and total ST indices (95 % bootstrap intervals)",
    "dgsm": "DGSM: bound C*nu/V on the total index ST (95 % bootstrap interval)",
}


def bar_chart(method: str, output: str, indices: dict):
    """A horizontal bar chart of one output's indices with their intervals (a Figure)."""
    from matplotlib.figure import Figure

    names = ranking(method, indices)[::-1]
    fig = Figure(figsize=(7, 0.3 * len(names) + 1.6), layout="constrained")
    ax = fig.subplots()
    bars = BARS[method]
    height = 0.8 / len(bars)
    for j, (key, conf) in enumerate(bars):
        values = [_num(indices[n][key]) for n in names]
        errors = [_num(indices[n][conf]) for n in names]
        pos = [i + (j - (len(bars) - 1) / 2) * height for i in range(len(names))]
        ax.barh(pos, values, height=height, xerr=errors, capsize=2, label=key)
    ax.set_yticks(range(len(names)), names, fontsize=8)
    ax.set_title(f"{output}\n{_TITLE[method]}", fontsize=9)
    ax.set_xlabel(_XLABEL[method].format(unit=output_unit(output)), fontsize=9)
    if len(bars) > 1:
        ax.legend(fontsize=8)
    ax.axvline(0.0, color="k", lw=0.5)
    return fig


def output_unit(output: str) -> str:
    """The unit of a built-in output (:data:`studies.gsa.outputs.UNITS`)."""
    return UNITS.get(output, "the output's unit")


def _num(value) -> float:
    return 0.0 if value is None or not math.isfinite(value) else float(value)


def save_figure(fig, path: Path) -> None:
    """Save a Figure as PNG atomically (:func:`tmeasy_sym.files.atomic_path`)."""
    with atomic_path(path) as temp:
        fig.savefig(temp, dpi=110, format="png")


def _write_text(path: Path, text: str) -> None:
    with atomic_write(path) as handle:
        handle.write(text)


def write_report(study, result, out) -> Path:
    """Write ``report.md``, ``indices.json`` and ``<output>.png`` to ``out``; the report's path."""
    out = Path(out)
    data = {"indices": result.to_dict(), "status_counts": result.status_counts}
    data["notes"] = {k: a.note for k, a in result.analyses.items()}
    _write_text(out / "indices.json", json.dumps(jsonable(data), indent=1) + "\n")
    lines = _head(study, result)
    for output, analysis in result.analyses.items():
        chart = f"{output}.png"
        save_figure(bar_chart(study.method, output, analysis.indices), out / chart)
        lines += _section(study, output, analysis, result.status_counts[output], chart)
    path = out / "report.md"
    _write_text(path, "\n".join(lines) + "\n")
    return path


def _version() -> str:
    import tmeasy_sym

    return tmeasy_sym.__version__


def _head(study, result) -> list[str]:
    what = "trajectories" if study.method == "morris" else "base samples"
    lines = [
        f"# Global sensitivity: {study.method}",
        "",
        f"{study.n} {what}, {result.samples} samples, seed {study.seed}, "
        f"{study.batch_size} samples per batch; this run evaluated {result.evaluated} "
        f"and reused {result.reused} from disk ({result.wall_time_s:.1f} s); "
        f"tmeasy-sym {_version()}.",
        "",
        "| input | distribution | range |",
        "| --- | --- | --- |",
    ]
    for i in study.space.inputs:
        a, b = i.bounds
        text = f"[{a:.6g}, {b:.6g}]" if i.dist == "unif" else f"mean {a:.6g}, sd {b:.6g}"
        lines.append(f"| {i.name} | {i.dist} | {text} |")
    return [*lines, ""]


def _section(study, output, analysis, counts, chart) -> list[str]:
    unit = UNITS.get(output, "")
    status = ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
    lines = [f"## {output}" + (f" [{unit}]" if unit else ""), "", f"Samples: {status}."]
    if analysis.note:
        lines.append(f"{analysis.note[0].upper()}{analysis.note[1:]}.")
    keys = KEYS[study.method]
    lines += ["", f"![{output}]({chart})", "", "| rank | input | " + " | ".join(keys) + " |"]
    lines.append("| --- " * (len(keys) + 2) + "|")
    order = ranking(study.method, analysis.indices)
    for rank, name in enumerate(order, start=1):
        cells = " | ".join(_fmt(analysis.indices[name][k]) for k in keys)
        lines.append(f"| {rank} | {name} | {cells} |")
    lines += ["", f"Ranked by {RANK_KEY[study.method]}.", ""]
    return lines


def _fmt(value) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.4g}"

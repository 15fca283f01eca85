"""``tmeasy fit``: TMeasy parameters fitted to a Magic Formula .tir file or a CSV of points."""

from __future__ import annotations

from ..errors import ParameterError
from ..fit import fit_tire
from ..fit.output import write_fit
from ..fit.plot import fit_figure
from ..params.checks import require_finite
from .helptext import command_help
from .paths import saved_figure


def _loads(text: str) -> tuple[float, ...]:
    """``0.5,1,1.5,2`` as floats (ParameterError naming --loads otherwise)."""
    try:
        values = tuple(float(part) for part in text.split(","))
    except ValueError:
        raise ParameterError("--loads", text, "must be comma-separated numbers") from None
    for value in values:
        if not (value > 0 and value < 1e3):
            raise ParameterError("--loads", text, "the factors must be finite and > 0")
    return values


def register(sub, common) -> None:
    """Add ``fit`` to the sub-parsers."""
    parser = sub.add_parser(
        "fit",
        parents=[common],
        help="fit TMeasy parameters to a Magic Formula .tir file or to measured points",
        **command_help(
            "Fit the TMeasy parameters (both loads, both directions, the trail and the radius"
            " weights where the source has them) by least squares with IPOPT and exact"
            " Jacobians, with the rules of the parameters as constraints.",
            details="A .tir file is sampled at the same wheel state in pure and combined slip"
            " (sx = kappa/(1+kappa), sy = -tan(alpha)/(1+kappa)); a CSV gives the columns sx,"
            " sy, Fz (optional camber_deg) and any of Fx, Fy, Mz.  The values the data cannot"
            " give (cx, cy, dx, dy, vN; for a CSV also r0, width, cz1, cz2) come from --tire"
            " and are listed as assumed.",
            outputs=(
                "rms_percent_of_peak, max_percent_of_peak (quantity -> pure/combined -> load)",
                "parameters {name: {value, stderr}}",
                "correlated_pairs",
                "unidentifiable",
                "active_rules",
                "at_bounds",
                "notes",
                "iterations",
                "solve_time_s",
                "solver_status",
                "out",
            ),
            examples=(
                "tmeasy fit --tir HMMWV_Pac02Tire.tir --out hmmwv-fit.toml --json",
                "tmeasy fit --csv measured.csv --tire hmmwv --out fit.toml --plot fit.png",
            ),
        ),
    )
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--tir", metavar="FILE", help="Magic Formula tire property file (.tir)")
    source.add_argument("--csv", dest="csv_in", metavar="FILE", help="measured points (.csv)")
    parser.add_argument(
        "--loads",
        default=None,
        metavar="FACTORS",
        help="load factors times FNOMIN*LFZO, e.g. 0.5,1,1.5,2 (default: those of 0.5,1,1.5,2"
        " inside FZMIN..FZMAX)",
    )
    parser.add_argument(
        "--camber-deg", type=float, default=0.0, help="camber of the .tir rows [deg]"
    )
    parser.add_argument(
        "--convention",
        choices=("paper", "chrono8"),
        default="paper",
        help="force equations of the fitted tire",
    )
    parser.add_argument("--out", required=True, metavar="FILE", help="the fitted tire (.toml)")
    parser.add_argument("--plot", metavar="FILE", help="measured against fitted curves per load")
    parser.set_defaults(func=run_fit, out_is_file=True)


def run_fit(args) -> dict:
    """Fit, write the TOML (and the plot); returns the summary of ``--json``."""
    if args.set:
        raise ParameterError("--set", args.set[0], "fit takes no --set")
    require_finite("--camber-deg", args.camber_deg)
    if not str(args.out).lower().endswith(".toml"):
        raise ParameterError("--out", args.out, "the fitted tire is written as a .toml file")
    loads = None if args.loads is None else _loads(args.loads)
    source = args.tir if args.tir is not None else args.csv_in
    result = fit_tire(
        source,
        loads=loads,
        camber_deg=args.camber_deg,
        convention=args.convention,
        base=args.tire,
    )
    write_fit(result, args.out)
    if args.plot:
        figure = fit_figure(result)
        with saved_figure(args.plot) as path:
            figure.savefig(path, dpi=110)
    summary = {**result.summary(), "out": str(args.out)}
    if not args.json:
        for line in result.table_lines():
            print(line)
        for text in result.notes:
            args.note(text)
    return summary

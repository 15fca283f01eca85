"""The written form of a fit: the TOML file with its header, the text table."""

from __future__ import annotations

from ..params.io_toml import write_toml


def header(result) -> str:
    """The comment header of the fitted tire's TOML file: source, loads, errors, assumptions."""
    tire = result.tire
    lines = [
        f"Tire set fitted by tmeasy fit (tmeasy_sym.fit.fit_tire) to {tire.source}.",
        f"Loads of the fit [N]: {', '.join(f'{Fz:.6g}' for Fz in result.data.loads)};"
        f" FzN = {tire.FzN:.6g} N is half the largest.",
        "RMS error in % of the pure-slip peak at each load (pure | combined):",
    ]
    for q, kinds in result.rms_percent_of_peak.items():
        pure = kinds.get("pure", {})
        comb = kinds.get("combined", {})
        cells = [
            f"{Fz} N {pure.get(Fz, float('nan')):.2f} | {comb.get(Fz, float('nan')):.2f}"
            for Fz in pure or comb
        ]
        lines.append(f"  {q}: " + "; ".join(cells))
    lines += [f"Note: {text}" for text in result.notes]
    if tire.assumed:
        lines.append(
            "Not from the source (ASSUMED, from the base tire): " + ", ".join(tire.assumed)
        )
    return "\n".join(lines)


def write_fit(result, path) -> None:
    """Write the fitted tire to ``path`` (atomically) with :func:`header`."""
    write_toml(result.tire, path, comment=header(result))


def table_lines(result) -> list[str]:
    """The RMS table of ``tmeasy fit`` without ``--json``."""
    out = [f"{'quantity':8s} {'kind':9s} {'Fz [N]':>10s} {'RMS %':>7s} {'max %':>7s}"]
    for q, kinds in result.rms_percent_of_peak.items():
        for kind, loads in kinds.items():
            for Fz, value in loads.items():
                worst = result.max_percent_of_peak[q][kind][Fz]
                out.append(f"{q:8s} {kind:9s} {Fz:>10s} {value:7.2f} {worst:7.2f}")
    out.append(f"IPOPT: {result.iterations} iterations, {result.solve_time_s:.2f} s")
    return out

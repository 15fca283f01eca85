"""The one table every benchmark prints: rows of
{benchmark, value, unit, baseline, ratio, target, met}."""

from __future__ import annotations


def print_table(rows: list[dict], *, title: str | None = None) -> None:
    """Print benchmark rows as a fixed-width table.

    ``baseline``, ``ratio``, ``target`` and ``met`` may be ``None`` (a row that
    only reports a figure).
    """
    if title:
        print(f"\n== {title}")
    print(
        f"{'benchmark':58s} {'value':>11s} {'unit':5s} {'baseline':>11s} {'ratio':>9s}"
        f"  {'target':14s} met"
    )
    for r in rows:
        base = "" if r.get("baseline") is None else f"{r['baseline']:.4g}"
        ratio = "" if r.get("ratio") is None else f"{r['ratio']:.1f}x"
        met = "" if r.get("met") is None else ("yes" if r["met"] else "NO")
        print(
            f"{r['benchmark']:58s} {r['value']:11.4g} {r['unit']:5s} {base:>11s} {ratio:>9s}"
            f"  {r.get('target') or '':14s} {met}"
        )


def row(benchmark, value, unit, baseline=None, ratio=None, target=None, met=None) -> dict:
    """One table row; ``ratio`` defaults to baseline/value when a baseline is given."""
    if ratio is None and baseline is not None and value:
        ratio = baseline / value
    return {
        "benchmark": benchmark,
        "value": value,
        "unit": unit,
        "baseline": baseline,
        "ratio": ratio,
        "target": target,
        "met": met,
    }

"""Generated bad command lines for every ``tmeasy`` subcommand.

Each case is ``(command, argv, words)``: ``argv`` is a full command line
whose placeholders ``{in}`` (a folder of bad input files, see
:func:`make_inputs`) and ``{tmp}`` (the run's own folder) are filled in at
run time; ``words`` is None or text the one error line must hold.  Every
case must exit 2 with one line before any computation.

The cases come from the parser itself (every float option gets NaN and
infinities, every int option a non-integer, every choice an unknown word)
and from tables of bad ``--set`` values, bad input files, bad output paths
and each command's own options.
"""

from __future__ import annotations

import argparse
import functools
import json
import re
from collections.abc import Iterator
from pathlib import Path

import tomli_w

import tmeasy_sym as tm
from tmeasy_sym.cli.main import build_parser
from tmeasy_sym.params.io_tir import tir_path
from tmeasy_sym.params.io_toml import tire_to_dict

#: Each command with the least arguments it needs (a valid, cheap run).
BASE: dict[str, list[str]] = {
    "hill": [],
    "fit": ["--tir", "{in}/good.tir", "--out", "{tmp}/fit.toml"],
    "forces": ["--sx", "0.1"],
    "curves": [],
    "parking": [],
    "tires": [],
    "vehicle": ["--maneuver", "side-slope"],
    "braking": ["--v0", "10"],
    "launch": ["--time", "1", "--nodes", "10"],
    "lane-change": ["--nodes", "50"],
    "abs": ["--v0", "5", "--nodes", "5", "--horizon-s", "0.04"],
    "codegen": ["--out", "{tmp}/code"],
    "contact": ["--road", "flat", "--points", "11"],
    "ride": [],
    "fmu": ["--out", "{tmp}/model.fmu"],
    "gsa": [
        "--method",
        "morris",
        "--outputs",
        "creep_velocity_mm_s",
        "--params",
        "vN,cx",
        "--trajectories",
        "2",
        "--out",
        "{tmp}/study",
    ],
    "sensitivity": ["--no-braking"],
    "study": ["--out", "{tmp}/study", "--quick"],
    "sweep": ["--param", "cx", "--values", "1e5", "--no-braking"],
}

#: Bad ``--set`` items: (item, words of the error).
BAD_SETS = [
    ("nosuch=1", "is not a known name"),
    ("cx", "NAME=VALUE"),
    ("cx=", None),
    ("cx=abc", None),
    ("cx=nan", "finite"),
    ("cx=inf", "finite"),
    ("cx=-1", "cx"),
    ("cx=1e300", "cx"),
    ("FzN=1e308", "FzN"),
    ("mu=-0.5", "mu"),
    ("vN=0", "vN"),
    ("FxM=-inf", "FxM"),
]

#: Bad ``--tire`` values: (value, words).
BAD_TIRES = [
    ("nosuch", "nosuch"),
    ("{in}/missing.toml", "not found"),
    ("{in}", "not a built-in tire"),
    ("{in}/binary.toml", "not a text"),
    ("{in}/empty.toml", "empty.toml"),
    ("{in}/nofxm.toml", "FxM"),
    ("{in}/huge.toml", "FzN"),
    ("{in}/nested.json", "nested too deeply"),
    ("{in}/nested.toml", "nested too deeply"),
    ("{in}/large.json", "limit"),
    ("{in}/garbage.json", "not a valid JSON file"),
    ("{in}/negative.toml", "cx"),
]

#: Float values no float option takes.
BAD_FLOATS = ["nan", "inf", "-inf", "1e999", "abc", ""]
#: Values no int option takes.
BAD_INTS = ["abc", "1.5", "1e3x", ""]

#: Bad output paths by kind: (path, words).
BAD_FILE_OUTPUTS = [
    ("{in}", "folder"),
    ("{tmp}/no/such/folder/out.png", "folder"),
    ("{tmp}/" + "x" * 300 + ".png", "name"),
    ("{in}/good.toml", None),  # an input of no run, but the tire of the runs that use it
]
BAD_PLOT_SUFFIXES = ["{tmp}/out", "{tmp}/out.txt", "{tmp}/out.tmp"]

#: Each command's own bad options: command -> [(extra argv, words)].
SPECIFIC: dict[str, list[tuple[list[str], str | None]]] = {
    "hill": [
        (["--road", "nosuch"], "road"),
        (["--road", "points:{in}/missing.csv"], "not found"),
        (["--road", "points:{in}/binary.toml"], "not a text"),
        (["--road", "points:{in}/bad_points.csv"], "two numbers"),
        (["--road", "bump:height=nan"], None),
        (["--set", "end=1e9"], "end"),
        (["--set", "release=1"], "release"),
        (["--set", "TD=1e308"], "TD"),
        (["--set", "alpha_deg=95"], "alpha_deg"),
        (["--csv", "{tmp}/same.png", "--plot", "{tmp}/same.png"], "same file"),
        (["--tire", "{in}/good.toml", "--csv", "{in}/good.toml"], "input"),
    ],
    "forces": [
        (["--fz", "0"], "--fz"),
        (["--fz", "-100"], "--fz"),
        (["--fz", "1e30"], "--fz"),
        (["--sx", "1e7"], "--sx"),
        (["--sy", "-1e7"], "--sy"),
        (["--camber-deg", "1e9"], None),
    ],
    "vehicle": [
        (["--maneuver", "mu-split-abs", "--set", "mu_left=-1"], "mu_left"),
        (["--maneuver", "mu-split-abs", "--set", "mu_right=9"], "mu_right"),
        (["--maneuver", "curve", "--set", "v0=1e9"], "v0"),
        (["--maneuver", "curve", "--set", "radius=0"], "radius"),
        (["--maneuver", "hill", "--set", "end=5"], "end"),
        (["--maneuver", "side-slope", "--set", "duration=-1"], "duration"),
        (["--maneuver", "side-slope", "--set", "beta_deg=80"], "beta_deg"),
        (["--vehicle", "{in}/missing.toml"], "not found"),
        (["--vehicle", "{in}/binary.toml"], "not a text"),
        (["--vehicle", "{in}/good.toml"], None),
    ],
    "launch": [
        (["--time", "0"], "time"),
        (["--time", "-1"], "time"),
        (["--time", "1e9"], "time"),
        (["--distance", "5"], "--distance"),  # with --time: one of the two
        (["--tdmax", "0"], "tdmax"),
        (["--tdmax", "-1500"], "tdmax"),
        (["--rate", "0"], "rate"),
        (["--slope-deg", "60"], "slope"),
        (["--slope-deg", "-90"], "slope"),
        (["--nodes", "0"], "nodes"),
        (["--nodes", "100000000"], "nodes"),
        (["--time-budget", "0"], "time_budget"),
    ],
    "abs": [
        (["--v0", "0"], "v0"),
        (["--v0", "-5"], "v0"),
        (["--tbmax", "0"], "tbmax"),
        (["--slope-deg", "90"], "slope"),
        (["--noise", "-0.1"], "noise"),
        (["--sample-ms", "0"], "sample"),
        (["--horizon-s", "0"], "horizon"),
        (["--horizon-s", "0.001"], "horizon"),  # shorter than one sample
        (["--nodes", "0"], "nodes"),
        (["--mu-jump", "abc"], "--mu-jump"),
    ],
    "lane-change": [
        (["--v0", "20"], "--v0"),  # only with --objective min-time
        (["--objective", "min-time"], "--v0"),  # min-time needs --v0
        (["--objective", "min-time", "--v0", "0"], "v0"),
        (["--objective", "min-time", "--v0", "-3"], "v0"),
        (["--nodes", "0"], "nodes"),
        (["--nodes", "100000000"], "nodes"),
        (["--time-budget", "0"], "time_budget"),
        (["--vehicle", "nosuch"], "nosuch"),
    ],
    "braking": [
        (["--v0", "0"], "v0"),
        (["--v0", "-5"], "v0"),
        (["--v0", "1e6"], "v0"),
        (["--tbmax", "1e308"], "TBmax"),
        (["--tbmax", "0"], "TBmax"),
        (["--rate", "1e308"], "rate"),
        (["--rate", "-1"], "rate"),
        (["--slope-deg", "90"], "slope"),
        (["--nodes", "0"], "nodes"),
        (["--nodes", "-3"], "nodes"),
        (["--nodes", "100000000"], "nodes"),
        (["--mu-jump", "abc"], "--mu-jump"),
        (["--mu-jump", "1,,2"], "--mu-jump"),
        (["--vehicle", "two-track", "--mu-split", "a,b"], "--mu-split"),
        (["--vehicle", "two-track", "--mu-split", "0.8"], "--mu-split"),
        (["--vehicle", "two-track", "--mu-split", "0.8,-1"], "mu"),
        (["--vehicle", "two-track", "--vehicle-set", "{in}/missing.toml"], "not found"),
    ],
    "codegen": [
        (["--newton", "0"], "newton"),
        (["--newton", "-1"], "newton"),
        (["--step", "0"], "step"),
        (["--step", "-1e-3"], "step"),
        (["--out", "{in}/good.toml"], None),
    ],
    "contact": [
        (["--road", "nosuch"], "road"),
        (["--road", "flat:x=1"], None),
        (["--points", "0"], "points"),
        (["--points", "100000000000"], "points"),
        (["--start", "5", "--end", "1"], None),
        (["--height", "1e300"], None),
        (["--camber", "1e300"], None),
        (["--road", "points:{in}/binary.toml"], "not a text"),
        (["--road", "points:{in}/nan_points.csv"], None),
    ],
    "ride": [
        (["--maneuver", "nosuch"], "--maneuver"),
        (["--road", "flat"], "unrecognized"),
    ],
    "fmu": [
        (["--model", "nosuch"], "--model"),
        (["--out", "{in}"], "folder"),
        (["--out", "{in}/good.toml"], None),
        (["--model", "nmpc-abs", "--nodes", "1"], "--nodes"),
        (["--model", "nmpc-abs", "--sample-ms", "0"], "--sample-ms"),
        (["--model", "nmpc-abs", "--horizon-s", "nan"], "--horizon-s"),
        (["--nodes", "3"], "--nodes"),
    ],
    "gsa": [
        (["--seed", "-1"], "seed"),
        (["--seed", "99999999999999999999"], "seed"),
        (["--plugin", "os:system"], "--plugin"),
        (["--plugin", "os.path:sep"], "--plugin"),
        (["--plugin", "nosuchmodule:x"], "--plugin"),
        (["--plugin", "json"], "--plugin"),
        (["--ranges", "{in}/binary.toml"], "not a text"),
        (["--ranges", "{in}/missing.toml"], "not found"),
        (["--ranges", "{in}/nested.toml"], "nested too deeply"),
        (["--ranges", "{in}/good.toml"], None),
        (["--ranges", "{in}/bad_ranges.toml"], None),
        (["--outputs", "nosuch"], "nosuch"),
        (["--outputs", ""], None),
        (["--params", "nosuch"], "nosuch"),
        (["--workers", "0"], "--workers"),
        (["--batch-size", "0"], "batch"),
        (["--trajectories", "0"], None),
        (["--method", "sobol", "--trajectories", "4"], "--trajectories"),
        (["--method", "morris", "--samples", "4"], "--samples"),
        (["--out", "{in}/good.toml"], None),
    ],
    "sensitivity": [
        (["--wrt", ""], "--wrt"),
        (["--wrt", "nosuch"], "nosuch"),
    ],
    "study": [
        (["--out", "{in}/good.toml"], None),
    ],
    "sweep": [
        (["--values", "1,,2"], "--values"),
        (["--values", ""], "--values"),
        (["--values", "a,b"], "--values"),
        (["--values", "1,nan"], "--values"),
        (["--values", ",".join(["1e5"] * 1001)], "--values"),
        (["--param", "nosuch"], "nosuch"),
        (["--param", "cx", "--values", "-1"], "cx"),
        (["--csv", "{tmp}/same.csv", "--plot", "{tmp}/same.csv"], None),
    ],
    "tires": [
        (["--json", "--set", "cx=1"], "no --set"),
        (["--guess", "205/55"], "--guess"),
        (["--guess", "abc"], "--guess"),
        (["--guess", ""], "--guess"),
        (["--guess", "205/55 R16 999Z"], "load index 999"),
        (["--guess", "205/55 R16 91Z"], "speed symbol"),
        (["--out", "{tmp}/guess.toml"], "--guess"),
        (["--guess", "205/55 R16 91V", "--out", "{tmp}/guess.txt"], ".toml"),
        (["--guess", "205/55 R16 91V", "--out", "{tmp}/no/such/guess.toml"], "--out"),
    ],
    "fit": [
        (["--loads", "0.5,4"], "--loads"),
        (["--loads", "0.5,,1"], "--loads"),
        (["--loads", "nan,1"], "--loads"),
        (["--loads", "1"], "--loads"),
        (["--tir", "{in}/nolateral.tir"], "[LATERAL_COEFFICIENTS]"),
        (["--tir", "{in}/nan.tir"], "PDX1"),
        (["--tir", "{in}/missing.tir"], "not found"),
        (["--out", "{tmp}/fit.txt"], "--out"),
        (["--out", "{in}/good.tir"], None),
        (["--tir", "{in}/good.toml"], "source"),
        (["--convention", "chrono9"], "chrono9"),
    ],
    "curves": [],
    "parking": [],
}


def make_inputs(folder: Path) -> Path:
    """Write the bad (and one good) input files the cases name into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    table = tire_to_dict(tm.paper_tire())
    good = {"format": "tmeasy-sym tire", "version": 1, "tire": table}

    def toml(name: str, tire: dict) -> None:
        (folder / name).write_text(tomli_w.dumps({**good, "tire": tire}))

    toml("good.toml", table)
    toml("nofxm.toml", {k: v for k, v in table.items() if k != "FxM"})
    toml("huge.toml", {**table, "FzN": 1e308})
    toml("negative.toml", {**table, "cx": -5.0})
    (folder / "binary.toml").write_bytes(bytes(range(256)) * 64)
    (folder / "empty.toml").write_text("")
    (folder / "nested.json").write_text("[" * 100_000 + "]" * 100_000)
    (folder / "nested.toml").write_text("x = " + "[" * 100_000 + "]" * 100_000 + "\n")
    (folder / "garbage.json").write_text('{"a": [1, 2,, }')
    with open(folder / "large.json", "w") as out:  # more than the 10 MiB input limit
        json.dump({"pad": "x" * (11 * 1024 * 1024)}, out)
    (folder / "bad_points.csv").write_text("x,z\n0,0\n1,2,3\n")
    (folder / "nan_points.csv").write_text("x,z\n0,0\n1,nan\n2,0\n")
    good_tir = tir_path("HMMWV_Pac02Tire.tir").read_text()
    (folder / "good.tir").write_text(good_tir)
    (folder / "nan.tir").write_text(re.sub(r"(?m)^PDX1 .*$", "PDX1 = nan", good_tir))
    lines = good_tir.splitlines()
    (folder / "nolateral.tir").write_text(
        "\n".join(line for line in lines if "[LATERAL_COEFFICIENTS]" not in line)
    )
    (folder / "bad_ranges.toml").write_text("[inputs.vN]\nbounds = [0.06, 0.04]\n")
    return folder


@functools.cache
def _parser() -> argparse.ArgumentParser:
    """The command line's parser, built once for every command's cases (0.08 s a build)."""
    return build_parser()


def _options(command: str) -> list[argparse.Action]:
    parser = _parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return [a for a in sub.choices[command]._actions if a.option_strings and a.dest != "help"]


def _with(base: list[str], option: str, value: str) -> list[str]:
    """``base`` with ``option`` set to ``value`` (replaced where ``base`` has it)."""
    argv = list(base)
    if option in argv:
        argv[argv.index(option) + 1] = value
        return argv
    return [*argv, option, value]


def _extend(base: list[str], extra: list[str]) -> list[str]:
    argv = list(base)
    i = 0
    while i < len(extra):
        option = extra[i]
        if i + 1 < len(extra) and not extra[i + 1].startswith("--"):
            argv = _with(argv, option, extra[i + 1])
            i += 2
        else:
            argv.append(option)
            i += 1
    return argv


def cases() -> Iterator[tuple[str, str, list[str], str | None]]:
    """(command, id, argv, words) of every generated case."""
    for command, base in BASE.items():
        actions = _options(command)
        names = {a.option_strings[-1] for a in actions}
        for action in actions:
            option = action.option_strings[-1]
            if action.type is float:
                for value in BAD_FLOATS:
                    words = None if value in ("abc", "") else option
                    yield command, f"{option}={value}", _with(base, option, value), words
            elif action.type is int:
                for value in BAD_INTS:
                    yield command, f"{option}={value}", _with(base, option, value), option
            elif action.choices:
                yield command, f"{option}=bogus", _with(base, option, "bogus"), "bogus"
        lists = "tires lists every built-in set"  # tires takes no --set or --tire
        for item, words in BAD_SETS:
            words = (
                lists
                if command == "tires"
                else "fit takes no --set"
                if command == "fit"
                else words
            )
            yield command, f"--set {item}", [*base, "--set", item], words
        for value, words in BAD_TIRES:
            words = lists if command == "tires" else words
            yield command, f"--tire {value}", [*base, "--tire", value], words
        for option in ("--csv", "--plot"):
            if option not in names or (command, option) == ("fit", "--csv"):  # an input there
                continue
            for path, words in BAD_FILE_OUTPUTS:
                if path == "{in}/good.toml":  # the run's own tire file as the output
                    argv = [*base, "--tire", path, option, path]
                    words = "input" if option == "--csv" else "--plot"  # .toml: not a figure
                    yield command, f"{option}=the tire file", argv, words
                    continue
                yield command, f"{option}={path[:30]}", _with(base, option, path), words
        if "--plot" in names:
            for path in BAD_PLOT_SUFFIXES:
                yield command, f"--plot={path}", _with(base, "--plot", path), "--plot"
        for extra, words in SPECIFIC[command]:
            yield command, " ".join(extra)[:60], _extend(base, extra), words
        yield command, "--bogus", [*base, "--bogus"], "--bogus"


def fill(argv: list[str], inputs: Path, tmp: Path) -> list[str]:
    return [a.replace("{in}", str(inputs)).replace("{tmp}", str(tmp)) for a in argv]

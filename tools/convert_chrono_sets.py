"""Regenerate the built-in Chrono tire sets (tmeasy_sym/params/sets/*.toml).

Usage::

    python tools/convert_chrono_sets.py CHRONO_DATA_DIR

``CHRONO_DATA_DIR`` holds Project Chrono's TMeasy files (HMMWV_TMeasyTire.json,
HMMWV_TMeasy_converted.json, suv_TMeasy_converted.json, from the repository
paths below).  Each set is read with tmeasy-sym's own reader and its defaults
(vN = 0.05 m/s, cubic, repair none) and written with its writer, with a
header naming its origin and the values the model does not use; then
``read_toml(file) == tire`` is checked.  The package never reads the Chrono
files itself: the TOML files are what ships.
"""

from __future__ import annotations

import sys
from pathlib import Path

from tmeasy_sym.params.io_chrono import read_chrono_json
from tmeasy_sym.params.io_toml import read_toml, write_toml

SETS = {
    "hmmwv": "data/vehicle/hmmwv/tire/HMMWV_TMeasyTire.json",
    "hmmwv-converted": "data/vehicle/hmmwv/tire/HMMWV_TMeasy_converted.json",
    "suv-converted": "data/vehicle/Nissan_Patrol/json/suv_TMeasy_converted.json",
}

SETS_DIR = Path(__file__).resolve().parent.parent / "tmeasy_sym" / "params" / "sets"


def header(name: str, repo_path: str, unused: tuple[str, ...]) -> str:
    """The comment block at the top of a set's TOML file."""
    file = Path(repo_path).name
    lines = [
        f"Built-in tire set '{name}' of tmeasy-sym.",
        f"Values of Project Chrono's TMeasy tire file {file}",
        f"(https://github.com/projectchrono/chrono, {repo_path}),",
        "Copyright (c) 2016, Project Chrono Development Team, BSD-3-Clause:",
        "see LICENSE-chrono in this folder.",
        "Converted with tmeasy-sym's own reader and writer (tools/convert_chrono_sets.py):",
        f"write_toml(read_chrono_json('{file}', name='{name}', source=...).tire, ...)",
        "with the reader's defaults (vN = 0.05 m/s, shape = cubic, repair = none).",
        "Values of the file the model does not use (not converted):",
        *(f"  {path}" for path in unused),
    ]
    return "\n".join(lines)


def convert(data_dir: Path) -> None:
    """Write every set of :data:`SETS` from the Chrono files in ``data_dir``."""
    for name, repo_path in SETS.items():
        source = f"Project Chrono (BSD-3-Clause), {repo_path}"
        read = read_chrono_json(
            data_dir / Path(repo_path).name, warn_unused=False, name=name, source=source
        )
        target = SETS_DIR / f"{name}.toml"
        write_toml(read.tire, target, comment=header(name, repo_path, read.unused))
        if read_toml(target) != read.tire:
            raise SystemExit(f"{target}: does not read back equal")
        print(f"{target.name}: {len(read.unused)} unused values")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    convert(Path(sys.argv[1]))

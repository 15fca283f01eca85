"""The light install: optional dependencies (the extras gsa and pandas) are
imported where they are used, and a missing one is one line with the install
command (exit status 2 on the command line)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tmeasy_sym.cli.main import main
from tmeasy_sym.errors import MissingExtraError, TMeasyError
from tmeasy_sym.extras import require_extra

HINT = 'pip install "tmeasy-sym[gsa]"'
#: The modules of the extras; the base install has none of them.
OPTIONAL = ("SALib", "scipy", "dask", "distributed", "pandas")


def block(monkeypatch, package: str) -> None:
    """Make ``import package`` and its submodules fail, as when it is not installed."""
    for name in [n for n in sys.modules if n.startswith(package + ".")]:
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.setitem(sys.modules, package, None)


def test_require_extra_returns_the_module():
    assert require_extra("json", "gsa") is json


@pytest.mark.parametrize("module", ["SALib", "SALib.sample.morris", "distributed"])
def test_a_missing_module_names_the_extra(monkeypatch, module):
    block(monkeypatch, module.partition(".")[0])
    with pytest.raises(MissingExtraError) as info:
        require_extra(module, "gsa", "tmeasy gsa")
    err = info.value
    assert isinstance(err, TMeasyError) and isinstance(err, ImportError)
    assert (
        str(err) == f"tmeasy gsa needs {module.partition('.')[0]}, an optional dependency: {HINT}"
    )


@pytest.mark.parametrize(
    "missing, extra_args",
    [
        ("SALib", []),
        ("scipy", []),
        ("distributed", ["--workers", "2"]),
    ],
)
def test_gsa_without_its_extra_exits_2_with_the_install_line(
    tmp_path, capsys, monkeypatch, missing, extra_args
):
    block(monkeypatch, missing)
    out = tmp_path / "study"
    argv = ["gsa", "--method", "morris", "--outputs", "creep_velocity_mm_s", "--out", str(out)]
    code = main([*argv, *extra_args])
    captured = capsys.readouterr()
    assert code == 2 and captured.out == ""
    assert captured.err.count("\n") == 1 and HINT in captured.err and missing in captured.err
    assert not out.exists()  # refused before anything was written


def test_the_library_and_every_command_load_without_the_extras():
    # A fresh interpreter in which the extras' modules cannot be imported, as in
    # a base install: the packages import, the parser (all subcommands) builds,
    # and to_pandas() says how to install pandas.
    code = f"""
import sys
sys.modules.update(dict.fromkeys({OPTIONAL!r}))
import ocp, studies, studies.gsa, studies.cli, tmeasy_sym
from tmeasy_sym.cli.main import build_parser
from tmeasy_sym.sim.results import require_pandas
build_parser()
try:
    require_pandas()
except ImportError as err:
    print(err)
"""
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert run.returncode == 0, run.stderr
    assert 'pip install "tmeasy-sym[pandas]"' in run.stdout

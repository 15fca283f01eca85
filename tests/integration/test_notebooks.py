"""The notebooks run from top to bottom (executed with nbclient).

One kernel per test process runs them all, one after another (the kernel's
start and the imports of casadi, matplotlib and tmeasy_sym, about 2 s a
notebook, are paid once): before each notebook it closes every figure, goes to
the notebooks' folder and forgets every name (``%reset -f``), so a notebook
that uses a name it does not define or import still fails.  What a shared
kernel keeps is the modules already imported and their caches (the model's
Functions, the loaded kernels), which change no value.  (A notebook that kills
its kernel fails, and so do the notebooks after it on the same worker: rerun
the first failure alone.)
"""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError
from nbclient.util import run_sync

FOLDER = Path(__file__).resolve().parents[2] / "notebooks"
NOTEBOOKS = sorted(FOLDER.glob("*.ipynb"))

#: Run before each notebook, in the shared kernel.
FRESH_START = f"""\
import os as _os, sys as _sys
if "matplotlib.pyplot" in _sys.modules:
    _sys.modules["matplotlib.pyplot"].close("all")
_os.chdir({str(FOLDER)!r})
del _os, _sys
%reset -f
"""


def test_notebooks_are_found_and_committed_without_outputs():
    assert [p.stem[:2] for p in NOTEBOOKS][:2] == ["01", "02"]
    for path in NOTEBOOKS:
        nb = nbformat.read(path, as_version=4)
        for cell in nb.cells:
            if cell.cell_type == "code":
                assert cell.outputs == [] and cell.execution_count is None, path.name


@pytest.fixture(scope="session")
def kernel():
    """The kernel manager of this process's one notebook kernel (started by its first use)."""
    starter = NotebookClient(nbformat.v4.new_notebook(), kernel_name="python3")
    manager = starter.create_kernel_manager()
    yield manager
    if manager.has_kernel:
        run_sync(manager.shutdown_kernel)(now=True)


def errors_of(nb) -> list:
    return [
        out
        for cell in nb.cells
        if cell.cell_type == "code"
        for out in cell.outputs
        if out.output_type == "error"
    ]


def test_a_fresh_start_forgets_the_previous_notebooks_names(kernel):
    first = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("left_behind = 1")])
    run(first, kernel)
    assert not errors_of(first)
    second = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("left_behind")])
    with pytest.raises(CellExecutionError, match="NameError"):
        run(second, kernel)


def run(nb, kernel) -> None:
    """Execute ``nb`` in the shared kernel after :data:`FRESH_START`."""
    nb.cells.insert(0, nbformat.v4.new_code_cell(FRESH_START))
    client = NotebookClient(
        nb, km=kernel, timeout=600, resources={"metadata": {"path": str(FOLDER)}}
    )
    try:
        client.execute()
    finally:
        if client.kc is not None:
            client.kc.stop_channels()


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, kernel):
    nb = nbformat.read(path, as_version=4)
    run(nb, kernel)
    assert not errors_of(nb)

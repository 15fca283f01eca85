"""The import graph of ``ocp``: no circles (issue 24), read with :mod:`ast` as for tmeasy_sym.

The helpers are those of :mod:`tests.unit.test_import_graph`.  That the
layers ``ocp.core``, ``ocp.verify`` and ``ocp.drive`` import no problem is
``tests/unit/test_ocp_core.py``'s test; this one holds the whole package to
no circle, function-level imports counted.
"""

from __future__ import annotations

from pathlib import Path

from tests.unit.test_import_graph import _describe_cycle, cycles, imports, modules

ROOT = Path(__file__).resolve().parents[2] / "ocp"


def test_ocp_has_no_import_circle():
    found = imports(modules(ROOT), package="ocp")
    assert len(found) > 50  # the graph is read (ocp has some 40 modules)
    circles = cycles(found)
    assert not circles, "\n".join(_describe_cycle(c, found) for c in circles)

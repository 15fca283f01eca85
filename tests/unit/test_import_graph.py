"""The import graph of ``tmeasy_sym``: no circles, and every import runs down the layers.

The test reads every module of the package with :mod:`ast` (it imports
nothing), collects its imports -- at module level *and* inside functions, with
relative imports resolved -- and builds the graph of ``tmeasy_sym`` modules.
It fails on

(a) an import circle: a strongly connected component of more than one
    module. Function-level imports count, since a circle dodged by a local
    import is still a circle (each module needs the other to work);
(b) an import against the layers below (:data:`LAYERS`): a module may import
    its own layer and the layers under it, never one above.

Imports under ``if TYPE_CHECKING:`` are left out: they never run, and they are
how annotations name a type of a higher layer without depending on it.

Imports inside functions are legitimate for heavy or optional third-party
packages (matplotlib and fmpy here; dask and SALib in ``studies``): they keep
``import tmeasy_sym`` cheap and let the core run without a display or the
extras, and the test leaves them alone. An import of a ``tmeasy_sym`` module
inside a function is allowed only in :data:`LAZY_OWN_IMPORTS`: the package's
face (each public name imported on first use) and ``cli.main.build_parser``
(an error while importing the commands is reported as a CLI error).

``python -m tests.unit.test_import_graph`` prints the counts (circles,
imports against the layers, imports inside functions) and the details.
The layers and the rule are described in ``docs/architecture.md``.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

PACKAGE = "tmeasy_sym"
ROOT = Path(__file__).resolve().parents[2] / PACKAGE

#: The layers, from the bottom: (name, module prefixes). A module's layer is
#: that of its longest matching prefix (``tmeasy_sym.model.batch`` is in
#: "kernels", the rest of ``tmeasy_sym.model`` in "model"). A module may
#: import any module of its own layer or of a layer below, never one above.
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    (
        "utilities",
        (
            "tmeasy_sym.errors",
            "tmeasy_sym.notes",
            "tmeasy_sym.files",
            "tmeasy_sym.cache",
            "tmeasy_sym.extras",
            "tmeasy_sym.sundials",
            "tmeasy_sym.version",
        ),
    ),
    ("laws", ("tmeasy_sym.laws",)),
    ("params", ("tmeasy_sym.params",)),
    ("road", ("tmeasy_sym.road",)),
    ("model", ("tmeasy_sym.model",)),
    (
        "problems",
        (
            "tmeasy_sym.sim.scenario",
            "tmeasy_sym.sim.phases",
            "tmeasy_sym.sim.results",
        ),
    ),
    ("kernels", ("tmeasy_sym.codegen", "tmeasy_sym.model.batch")),
    ("sim", ("tmeasy_sym.sim",)),
    (
        "plotting",
        (
            "tmeasy_sym.road.plotting",
            "tmeasy_sym.sim.plotting",
            "tmeasy_sym.sim.vehicle_plotting",
            "tmeasy_sym.sim.parking_plot",
        ),
    ),
    ("fit, fmu", ("tmeasy_sym.fit", "tmeasy_sym.fmu")),
    ("cli", ("tmeasy_sym.cli", "tmeasy_sym.__main__")),
    ("face", ("tmeasy_sym",)),
)


#: Modules that may import ``tmeasy_sym`` modules inside functions, and why.
LAZY_OWN_IMPORTS = {
    "tmeasy_sym": "the face imports each public name on first use",
    "tmeasy_sym.cli.main": "build_parser reports an import error as a CLI error",
}


@dataclass(frozen=True, slots=True)
class Import:
    """One import of a ``tmeasy_sym`` module by another."""

    source: str
    target: str
    line: int
    in_function: bool


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules(root: Path = ROOT) -> dict[str, Path]:
    """Every module of the package in ``root``: dotted name -> file."""
    return {module_name(p, root): p for p in sorted(root.rglob("*.py"))}


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _resolve(name: str, level: int, here: str, is_package: bool) -> str:
    if level == 0:
        return name
    base = here.split(".") if is_package else here.split(".")[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join([*base, name] if name else base)


def _walk(tree: ast.AST, in_function: bool = False):
    """Yield (import node, inside a function) outside ``if TYPE_CHECKING:``."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                yield from _walk(ast.Module(body=[child], type_ignores=[]), in_function)
            continue
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node, in_function
        inner = in_function or isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
        yield from _walk(node, inner)


def imports(known: dict[str, Path] | None = None, package: str = PACKAGE) -> list[Import]:
    """Every import of a ``package`` module by a module of ``known`` (tmeasy_sym's)."""
    known = modules() if known is None else known
    found: list[Import] = []
    for name, path in known.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        is_package = path.name == "__init__.py"
        for node, in_function in _walk(tree):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            else:
                base = _resolve(node.module or "", node.level, name, is_package)
                # ``from pkg import sub`` imports the submodule when there is one
                targets = [
                    f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names
                ]
            for target in dict.fromkeys(targets):
                while target and target not in known:
                    target = target.rpartition(".")[0]
                edge = Import(name, target, node.lineno, in_function)
                if target.startswith(package) and target != name and edge not in found:
                    found.append(edge)
    return found


def local_imports() -> int:
    """How many import statements (of any package) sit inside functions."""
    count = 0
    for path in modules().values():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        count += sum(inner for _, inner in _walk(tree))
    return count


def layer(module: str) -> int:
    """The number of a module's layer (0 is the bottom)."""
    best, best_len = None, -1
    for number, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            matches = module == prefix or module.startswith(prefix + ".")
            if matches and len(prefix) > best_len:
                best, best_len = number, len(prefix)
    if best is None:
        raise LookupError(f"{module} is in no layer of LAYERS; add it")
    return best


def cycles(found: list[Import]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    graph: dict[str, set[str]] = {}
    for edge in found:
        graph.setdefault(edge.source, set()).add(edge.target)
        graph.setdefault(edge.target, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                components.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return components


def against_layers(found: list[Import]) -> list[Import]:
    """The imports of a module from a layer above its own."""
    return [e for e in found if layer(e.target) > layer(e.source)]


def _describe(edge: Import) -> str:
    where = "inside a function" if edge.in_function else "module level"
    return (
        f"{edge.source} (layer {LAYERS[layer(edge.source)][0]}) imports {edge.target} "
        f"(layer {LAYERS[layer(edge.target)][0]}), line {edge.line}, {where}"
    )


def _describe_cycle(component: list[str], found: list[Import]) -> str:
    members = set(component)
    edges = [e for e in found if e.source in members and e.target in members]
    lines = [f"  {e.source} -> {e.target} (line {e.line})" for e in edges]
    return f"circle of {len(component)} modules: {', '.join(component)}\n" + "\n".join(lines)


def test_every_module_has_a_layer():
    for name in modules():
        layer(name)


def test_no_import_circles():
    found = imports()
    components = cycles(found)
    assert not components, "import circles in tmeasy_sym:\n" + "\n".join(
        _describe_cycle(c, found) for c in components
    )


def test_no_import_against_the_layers():
    bad = against_layers(imports())
    assert not bad, (
        "imports against the layers (a module may import its own layer and those below;"
        " see docs/architecture.md):\n" + "\n".join(_describe(e) for e in bad)
    )


def test_own_imports_inside_functions_only_where_laziness_is_the_point():
    local = [e for e in imports() if e.in_function and e.source not in LAZY_OWN_IMPORTS]
    assert not local, (
        "imports of tmeasy_sym modules inside functions (move them to the top; a circle"
        " they dodge is still a circle):\n" + "\n".join(_describe(e) for e in local)
    )


def test_the_graph_sees_relative_function_level_imports():
    """The reader itself: a relative import inside a function is an edge."""
    found = imports()
    assert any(e.in_function for e in found)
    assert any(e.source == "tmeasy_sym.cli.main" for e in found)


def main() -> None:
    found = imports()
    components = cycles(found)
    bad = against_layers(found)
    local = [e for e in found if e.in_function]
    print(f"modules: {len(modules())}, imports of tmeasy_sym modules: {len(found)}")
    print(f"circles (strongly connected components > 1 module): {len(components)}")
    for c in components:
        print(_describe_cycle(c, found))
    print(f"imports against the layers: {len(bad)}")
    for e in bad:
        print("  " + _describe(e))
    print(f"import statements inside functions (any package): {local_imports()}")
    print(
        f"imports of tmeasy_sym modules inside functions (one per imported module): {len(local)}"
    )
    for e in local:
        print(f"  {e.source} -> {e.target} (line {e.line})")


if __name__ == "__main__":
    main()


def test_a_circle_closed_inside_a_function_and_an_upward_import_are_found():
    """The checks themselves, on a made-up graph."""
    made_up = [
        Import("tmeasy_sym.model.a", "tmeasy_sym.model.b", 1, False),
        Import("tmeasy_sym.model.b", "tmeasy_sym.model.a", 9, True),
        Import("tmeasy_sym.params.c", "tmeasy_sym.sim.d", 3, False),
    ]
    assert cycles(made_up) == [["tmeasy_sym.model.a", "tmeasy_sym.model.b"]]
    assert against_layers(made_up) == [made_up[2]]
    assert "line 3" in _describe(made_up[2])

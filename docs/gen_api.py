"""Write the API reference pages, one per subpackage (run by mkdocs-gen-files).

Each page lists the modules found in the package's folder, so a new module
appears without editing the documentation; mkdocstrings renders their
docstrings (NumPy style).  Public names come first: the ``tmeasy_sym`` page
opens with a table of the package's ``__all__`` (what ``import tmeasy_sym
as tm`` gives), and each page puts the modules that define a public name
(of ``tmeasy_sym.__all__`` or of its own package's ``__all__``) before the
internal ones.
"""

from __future__ import annotations

import importlib
import inspect
import re
from pathlib import Path

import mkdocs_gen_files

import tmeasy_sym

ROOT = Path(__file__).resolve().parent.parent

# page -> (title, package, blurb)
PAGES = {
    "tmeasy_sym": ("tmeasy_sym", "tmeasy_sym", "The package's top level and its errors."),
    "laws": (
        "tmeasy_sym.laws",
        "tmeasy_sym.laws",
        "The laws under the parameters: load dependence, regularizations, wheel loads.",
    ),
    "model": ("tmeasy_sym.model", "tmeasy_sym.model", "The symbolic tire and car models."),
    "params": (
        "tmeasy_sym.params",
        "tmeasy_sym.params",
        "Parameter dataclasses, validation, readers, writers and built-in sets.",
    ),
    "road": (
        "tmeasy_sym.road",
        "tmeasy_sym.road",
        "Road surfaces, the road SPEC language, contact geometry and normal force.",
    ),
    "sim": ("tmeasy_sym.sim", "tmeasy_sym.sim", "Scenarios, simulation (RODAS or IDAS), results."),
    "codegen": (
        "tmeasy_sym.codegen",
        "tmeasy_sym.codegen",
        "C code generation: fixed-step loops, batch kernels, the RODAS integrator.",
    ),
    "fit": (
        "tmeasy_sym.fit",
        "tmeasy_sym.fit",
        "TMeasy parameters fitted to a Magic Formula file or measured points.",
    ),
    "fmu": ("tmeasy_sym.fmu", "tmeasy_sym.fmu", "FMI 2.0 FMUs built from the generated C."),
    "cli": ("tmeasy_sym.cli", "tmeasy_sym.cli", "The `tmeasy` command line."),
    "ocp": (
        "ocp",
        "ocp",
        "Optimal control: the core, its replay, the driver, the launch and braking problems.",
    ),
    "studies": ("studies", "studies", "Sensitivity studies of holding, creep and braking."),
}


def _modules(package: str, recursive: bool) -> list[str]:
    """Dotted names of the public modules (and subpackages) in a package folder."""
    folder = ROOT.joinpath(*package.split("."))
    names = []
    for path in sorted(folder.iterdir()):
        if path.name.startswith("_"):
            continue
        if path.suffix == ".py":
            names.append(f"{package}.{path.stem}")
        elif recursive and (path / "__init__.py").exists():
            names.append(f"{package}.{path.name}")
            names.extend(_modules(f"{package}.{path.name}", recursive))
    return names


def _has_docstring(package: str) -> bool:
    init = ROOT.joinpath(*package.split("."), "__init__.py")
    return init.exists() and init.read_text(encoding="utf-8").lstrip().startswith(('"""', "'''"))


def _defining_module(value: object) -> str | None:
    module = getattr(value, "__module__", None)
    return module if isinstance(module, str) else None


def public_modules() -> set[str]:
    """Modules that define a name of ``tmeasy_sym.__all__`` or of a package's ``__all__``."""
    found = set(tmeasy_sym._FACE.values())
    for package in {package for _title, package, _blurb in PAGES.values()}:
        module = importlib.import_module(package)
        for name in getattr(module, "__all__", ()):
            defined = _defining_module(getattr(module, name))
            if defined:
                found.add(defined)
    return found


ROLE = re.compile(r":(?:py:)?[a-z]+:`(?P<short>~?)(?P<target>[^`]+)`")


def _summary(value: object) -> str:
    """The first paragraph of the docstring, its Sphinx roles as code, fit for a table cell."""
    doc = inspect.getdoc(value) or ""
    text = doc.split("\n\n", 1)[0].replace("\n", " ").replace("|", "\\|")

    def code(match: re.Match) -> str:
        target = match["target"].lstrip(".")
        return f"`{target.rsplit('.', 1)[-1] if match['short'] else target}`"

    return ROLE.sub(code, text)


def _own_names(package: str) -> list[str]:
    """Names of the package's ``__all__`` that its ``__init__`` defines itself."""
    module = importlib.import_module(package)
    return [
        name
        for name in getattr(module, "__all__", ())
        if not name.startswith("_") and _defining_module(getattr(module, name)) == package
    ]


def face_table() -> str:
    """The Markdown table of ``tmeasy_sym.__all__``: name (linked), defining module, summary."""
    rows = ["| name | what |", "|---|---|"]
    for name in tmeasy_sym.__all__:
        if name.startswith("_"):
            continue  # __version__
        value = getattr(tmeasy_sym, name)
        module = _defining_module(value) or "tmeasy_sym"
        path = f"{module}.{getattr(value, '__qualname__', name)}"
        rows.append(f"| [`{name}`][{path}] | {_summary(value)} (`{module}`) |")
    return "\n".join(rows) + "\n"


def _module_block(module: str, level: int) -> str:
    return f"::: {module}\n    options:\n      heading_level: {level}\n"


def render(title: str, package: str, blurb: str, public: set[str]) -> str:
    """The Markdown of one API page."""
    lines = [f"# {title}\n", blurb + "\n"]
    if _has_docstring(package):
        options = "    options:\n      members: false\n      show_root_heading: false\n"
        lines.append(f"::: {package}\n{options}")
    if package == "tmeasy_sym":
        lines.append("## The public face {#face}\n")
        lines.append(
            "What `import tmeasy_sym as tm` gives (`tmeasy_sym.__all__`); each name "
            "links to its documentation in the module that defines it.\n"
        )
        lines.append(face_table())
        # The names the package's __init__ defines itself.
        lines += [_module_block(f"{package}.{name}", 3) for name in _own_names(package)]
    # The top-level page lists only its own modules; each subpackage has its page.
    recursive = package != "tmeasy_sym"
    modules = []
    for module in _modules(package, recursive):
        folder = ROOT.joinpath(*module.split("."))
        if folder.is_dir() and not _has_docstring(module):
            continue
        modules.append(module)
    first = [m for m in modules if m in public]
    rest = [m for m in modules if m not in public]
    if first and rest:
        lines.append("## Public modules {#public}\n")
        lines.append("The modules that define the public names.\n")
        lines += [_module_block(m, 3) for m in first]
        lines.append("## Internal modules {#internal}\n")
        lines.append("What the public modules are built from.\n")
        lines += [_module_block(m, 3) for m in rest]
    else:
        lines.append("## Modules {#modules}\n")
        lines += [_module_block(m, 3) for m in modules]
    return "\n".join(lines)


PUBLIC = public_modules()
for page, (title, package, blurb) in PAGES.items():
    name = f"api/{page}.md"
    with mkdocs_gen_files.open(name, "w") as handle:
        handle.write(render(title, package, blurb, PUBLIC))

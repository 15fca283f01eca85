"""Write the API reference pages, one per subpackage (run by mkdocs-gen-files).

Each page lists the modules found in the package's folder, so a new module
appears without editing the documentation; mkdocstrings renders their
docstrings (NumPy style).
"""

from __future__ import annotations

from pathlib import Path

import mkdocs_gen_files

ROOT = Path(__file__).resolve().parent.parent

# page -> (title, package, blurb)
PAGES = {
    "tmeasy_sym": ("tmeasy_sym", "tmeasy_sym", "The package's top level and its errors."),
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
    "fmu": ("tmeasy_sym.fmu", "tmeasy_sym.fmu", "FMI 2.0 FMUs built from the generated C."),
    "cli": ("tmeasy_sym.cli", "tmeasy_sym.cli", "The `tmeasy` command line."),
    "ocp": ("ocp", "ocp", "The minimum-distance braking optimal control problem."),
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


def render(title: str, package: str, blurb: str) -> str:
    """The Markdown of one API page."""
    lines = [f"# {title}\n", blurb + "\n"]
    if _has_docstring(package):
        options = "    options:\n      members: false\n      show_root_heading: false\n"
        lines.append(f"::: {package}\n{options}")
    # The top-level page lists only its own modules; each subpackage has its page.
    recursive = package != "tmeasy_sym"
    for module in _modules(package, recursive):
        folder = ROOT.joinpath(*module.split("."))
        if folder.is_dir() and not _has_docstring(module):
            continue
        lines.append(f"::: {module}\n")
    return "\n".join(lines)


for page, (title, package, blurb) in PAGES.items():
    name = f"api/{page}.md"
    with mkdocs_gen_files.open(name, "w") as handle:
        handle.write(render(title, package, blurb))

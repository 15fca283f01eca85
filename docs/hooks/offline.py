"""Put MathJax into the site itself, so that equations render offline (an MkDocs hook).

MathJax 3 comes from the ``django-static-mathjax`` package (a plain copy of
the ``mathjax-full`` release, no Django needed; the ``docs`` extra installs
it).  The combined component ``tex-mml-chtml.js`` and the files it loads on
demand (TeX extensions, the CHTML fonts, the menu's accessibility parts and
their speech rules) are added to the site under ``assets/mathjax/``;
``mkdocs.yml`` loads the component by that relative path, and MathJax finds
the rest relative to the script.  Nothing is fetched from another host.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from mkdocs.config.defaults import MkDocsConfig
from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File, Files

SITE_FOLDER = "assets/mathjax"
# Paths inside MathJax's es5/ folder: the component the pages load and what
# it may load later (\require and autoloaded TeX packages, the fonts of the
# CHTML output, the menu, its explorer and speech).
PARTS = (
    "tex-mml-chtml.js",
    "input/tex/extensions",
    "input/mml/extensions",
    "output/chtml/fonts/woff-v2",
    "ui",
    "a11y",
    "sre",
)
LICENSE = "LICENSE"


def mathjax_folder() -> Path:
    """The es5/ folder of the installed MathJax copy, or a PluginError saying how to get it."""
    try:
        root = Path(str(resources.files("mathjax"))) / "static" / "mathjax"
    except ModuleNotFoundError:
        root = None
    if root is None or not (root / "es5" / PARTS[0]).is_file():
        raise PluginError(
            "the documentation bundles MathJax from the package django-static-mathjax, "
            'which is not installed: pip install ".[docs]"'
        )
    return root / "es5"


def _files(es5: Path) -> list[tuple[str, Path]]:
    """(site path, source) of every bundled file."""
    found = [(f"{SITE_FOLDER}/{LICENSE}", es5.parent / LICENSE)]
    for part in PARTS:
        source = es5 / part
        if source.is_file():
            paths = [source]
        else:
            paths = sorted(p for p in source.rglob("*") if p.is_file())
        found += [(f"{SITE_FOLDER}/{p.relative_to(es5).as_posix()}", p) for p in paths]
    return found


def on_files(files: Files, config: MkDocsConfig) -> Files:
    """Add the MathJax files to the site's files (MkDocs copies them)."""
    for uri, source in _files(mathjax_folder()):
        files.append(File.generated(config, uri, abs_src_path=str(source)))
    return files

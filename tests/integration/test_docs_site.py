"""The built documentation site works offline and shows no raw docstring markup.

Builds the site once (``mkdocs build --strict`` into a temporary folder, as CI
does; about 40-80 s on a 2-core machine, most of it the figures) and checks
the HTML.  Where the environment variable ``TMEASY_DOCS_SITE`` names a site
that ``mkdocs build --strict`` has just built (``.ci/run`` builds it once,
before the tests, and passes it on), the tests check that site instead of
building a second one:

- no page loads a script, style, font, image or frame from another host (links
  to other sites are fine), every local file a page loads is in the site, and
  no stylesheet of the site imports one from another host;
- the equations' renderer (MathJax) is in the site and loaded from it;
- the API pages hold no raw Sphinx role (``:func:`...```, ``:mod:``,
  ``:class:`` ...), and a role of the docstrings became a link.

Runs only where the ``docs`` extra is installed (``pip install ".[docs]"``);
``-m "not docs"`` leaves it out.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urljoin, urlsplit

import pytest

for _module in ("mkdocs", "material", "mkdocstrings_handlers.python", "mkdocs_gen_files"):
    pytest.importorskip(_module, reason="the documentation needs the docs extra")

pytestmark = pytest.mark.docs

ROOT = Path(__file__).resolve().parents[2]
# Tag -> attributes through which a page loads a resource (not <a href>).
LOADING = {
    "script": ("src",),
    "link": ("href",),
    "img": ("src", "srcset"),
    "iframe": ("src",),
    "source": ("src", "srcset"),
    "video": ("src", "poster"),
    "audio": ("src",),
    "embed": ("src",),
    "object": ("data",),
}
CSS_URL = re.compile(r"""url\(\s*['"]?([^'")]+)|@import\s+['"]([^'"]+)""")
ROLE = re.compile(r":(?:py:)?(?:func|mod|class|meth|attr|data|exc|obj|const):`")


class _Loads(HTMLParser):
    """The URLs a page loads, and its inline styles."""

    def __init__(self) -> None:
        super().__init__()
        self.urls: list[tuple[str, str]] = []
        self.styles: list[str] = []
        self._in_style = False

    def handle_starttag(self, tag, attrs):
        values = dict(attrs)
        for name in LOADING.get(tag, ()):
            value = values.get(name)
            if not value:
                continue
            parts = value.split(",") if name == "srcset" else [value]
            self.urls += [(tag, part.strip().split(" ")[0]) for part in parts]
        if values.get("style"):
            self.styles.append(values["style"])
        self._in_style = tag == "style"

    def handle_endtag(self, tag):
        self._in_style = False

    def handle_data(self, data):
        if self._in_style:
            self.styles.append(data)


def _external(url: str) -> bool:
    parts = urlsplit(url)
    return bool(parts.scheme in ("http", "https") or parts.netloc)


def _local_file(site: Path, page: Path, url: str) -> Path | None:
    """The site file a relative URL of ``page`` names (None for data: and fragments)."""
    parts = urlsplit(url)
    if parts.scheme or not parts.path:
        return None
    base = "/" + page.relative_to(site).as_posix()
    path = unquote(urlsplit(urljoin(base, parts.path)).path).lstrip("/")
    target = site / path
    return target / "index.html" if target.is_dir() else target


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    built = os.environ.get("TMEASY_DOCS_SITE")
    if built:
        folder = Path(built)
        assert (folder / "index.html").is_file(), (
            f"TMEASY_DOCS_SITE={built!r} names no built site (it has no index.html)"
        )
        return folder
    folder = tmp_path_factory.mktemp("site")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "DISABLE_MKDOCS_2_WARNING": "true"}
    command = [sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet"]
    done = subprocess.run(
        [*command, "--site-dir", str(folder)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == 0, f"mkdocs build --strict failed:\n{done.stderr[-4000:]}"
    return folder


def _pages(site: Path) -> list[Path]:
    pages = sorted(site.rglob("*.html"))
    assert len(pages) > 20, pages
    return pages


def test_no_page_loads_anything_from_another_host(site):
    external, missing = [], []
    for page in _pages(site):
        parser = _Loads()
        parser.feed(page.read_text(encoding="utf-8"))
        urls = list(parser.urls)
        for style in parser.styles:
            urls += [("style", a or b) for a, b in CSS_URL.findall(style)]
        for tag, url in urls:
            if _external(url):
                external.append(f"{page.relative_to(site)}: <{tag}> {url}")
            else:
                target = _local_file(site, page, url)
                if target is not None and not target.is_file():
                    missing.append(f"{page.relative_to(site)}: <{tag}> {url}")
    assert not external, "\n".join(external[:20])
    assert not missing, "\n".join(missing[:20])


def test_no_stylesheet_imports_from_another_host(site):
    found = []
    for sheet in sorted(site.rglob("*.css")):
        for a, b in CSS_URL.findall(sheet.read_text(encoding="utf-8", errors="replace")):
            if _external(a or b):
                found.append(f"{sheet.relative_to(site)}: {a or b}")
    assert not found, "\n".join(found[:20])


def test_equations_are_rendered_by_the_sites_own_mathjax(site):
    page = site / "model" / "characteristic" / "index.html"
    html = page.read_text(encoding="utf-8")
    assert 'class="arithmatex"' in html  # the page has equations
    sources = re.findall(r'<script[^>]+src="([^"]*mathjax[^"]*)"', html)
    component = [s for s in sources if s.endswith("tex-mml-chtml.js")]
    assert component, sources
    assert _local_file(site, page, component[0]).is_file()
    fonts = site / "assets" / "mathjax" / "output" / "chtml" / "fonts" / "woff-v2"
    assert (fonts / "MathJax_Main-Regular.woff").is_file()


def test_api_pages_have_no_raw_sphinx_roles(site):
    pages = sorted((site / "api").rglob("*.html"))
    assert len(pages) >= 10, pages
    raw = []
    for page in pages:
        text = page.read_text(encoding="utf-8")
        raw += [f"{page.relative_to(site)}: {m.group(0)}" for m in ROLE.finditer(text)]
    assert not raw, "\n".join(raw[:20])
    # The module docstring of tmeasy_sym.model.batch says :func:`steady_forces`.
    model = (site / "api" / "model" / "index.html").read_text(encoding="utf-8")
    link = re.search(r'<a [^>]*href="[^"]*#tmeasy_sym\.model\.batch\.steady_forces"', model)
    assert link, "the role :func:`steady_forces` did not become a link"

"""Read the project's docstrings as they are written (a Griffe extension for mkdocstrings).

Two things the NumPy parser does not know:

- Sphinx roles (``:func:`name```, ``:class:`~a.b.C```, ``:mod:`.hill```,
  ``:data:``, ``:meth:``, ``:attr:``, ``:exc:``, ``:obj:``) become
  cross-references.  A target is resolved as Sphinx would: a leading ``.``
  relative to the module's package, a name through the object's scope (its
  class, its module and the module's imports), the public face of
  ``tmeasy_sym``, or, for a bare name, the one object of that name in the
  loaded packages.  The link is an optional autoref, so a target that is
  not in the site (CasADi, NumPy) shows as code without a warning; ``~``
  shows the last component only, as in Sphinx.
- An item ``name : words`` of Parameters, Returns, Yields or Attributes whose
  words are no type (``wheel load [N]``, ``number of points (1 when ...)``)
  keeps its name, and the words become its description; its type then comes
  from the signature.  A type is what NumPy docstrings write: type names,
  ``of``, ``or``, ``|``, shapes in brackets, choices in braces, ``optional``.
  A Returns section written as prose over several lines (``dict with
  ``ode`` and ...``) is read as one description; the parser would take each
  line as a return type.
- ``text::`` before a literal block reads ``text:``, as in reStructuredText.
"""

from __future__ import annotations

import html
import re
from typing import Any

import griffe

ROLE = re.compile(
    r":(?:py:)?(?P<role>func|class|mod|data|meth|attr|exc|obj|const):`(?P<body>[^`]+)`"
)
SECTIONS = {"Parameters", "Other Parameters", "Returns", "Yields", "Receives", "Attributes"}
PROSE_SECTIONS = {"Returns", "Yields", "Receives"}
NAME = r"\*{0,2}[_a-zA-Z]\w*"
NAME_TYPE = re.compile(rf"^(?P<name>{NAME}(?:,\s*{NAME})*)\s*:\s*(?P<type>.*)$")
# Lower-case words that name a type in the project's docstrings.
TYPE_NAMES = {
    "float", "int", "str", "bool", "dict", "list", "tuple", "set", "frozenset", "bytes",
    "ndarray", "array", "1-d array", "sequence", "mapping", "iterable", "callable",
    "object", "path", "hashable", "number", "symbolic", "casadi expression",
    "none", "any",
}  # fmt: skip


def _dash_line(line: str) -> bool:
    return len(line.strip()) > 1 and set(line.strip()) == {"-"}


def _without_brackets(text: str) -> str:
    previous = None
    while previous != text:
        previous = text
        text = re.sub(r"\([^()]*\)|\[[^\[\]]*\]|\{[^{}]*\}", "", text)
    return text.strip()


def _type_like(text: str) -> bool:
    """Whether the words after ``name :`` are a NumPy type (see the module docstring)."""
    text = re.sub(r",\s*optional\s*$", "", _without_brackets(text.strip()))
    text = re.sub(r"\s+of\s*$", "", text)  # "tuple of (str, int)"
    tokens = [t.strip() for t in re.split(r"\s+of\s+|\s+or\s+|\||,", text)]
    if not text or not all(tokens):
        return not text
    for token in tokens:
        if token.lower() in TYPE_NAMES or re.fullmatch(r'"[^"]*"', token):
            continue
        if re.fullmatch(r"[A-Za-z_][\w]*(?:\.[A-Za-z_]\w*)+|[A-Z]\w*", token):
            continue  # casadi.Function, TireParameters, SX
        return False
    return True


def sections_as_written(text: str) -> str:
    """The docstring with each item section put in the NumPy form its words mean."""
    lines = text.split("\n")
    out: list[str] = []
    index = 0
    while index < len(lines):
        line = lines[index]
        out.append(line)
        title = line.strip()
        if not (title in SECTIONS and index + 1 < len(lines) and _dash_line(lines[index + 1])):
            index += 1
            continue
        out.append(lines[index + 1])
        start = index = index + 2
        while index < len(lines) and not (index + 1 < len(lines) and _dash_line(lines[index + 1])):
            index += 1
        out.extend(_section_block(lines[start:index], prose=title in PROSE_SECTIONS))
    return "\n".join(out)


def _section_block(block: list[str], *, prose: bool) -> list[str]:
    """One section's lines (after the dashes), rewritten where they are not NumPy's form."""
    while block and not block[-1].strip():
        block = block[:-1]
    trailing = [""] if block else []
    items: list[list[str]] = []
    for line in block:
        if line.strip() and not line.startswith(" "):
            items.append([line])
        elif items:
            items[-1].append(line)
    if not items:
        return block
    if prose and NAME_TYPE.match(items[0][0]) is None and not _type_like(items[0][0]):
        # Prose: the whole section is the description of one unnamed item.
        body = [f"    {line.strip()}" if line.strip() else "" for line in block]
        return [":", *body, *trailing]
    rewritten: list[str] = []
    for item in items:
        head, rest = item[0], item[1:]
        match = NAME_TYPE.match(head)
        if match and match["type"] and not _type_like(match["type"]):
            rewritten += [f"{match['name']} :", f"    {match['type']}", *rest]
        else:
            rewritten += item
    return [*rewritten, *trailing]


class _Resolver:
    """Finds the full path of a role's target from an object's scope."""

    def __init__(self, collection: Any, face: dict[str, str]):
        self.collection = collection
        self.face = face
        self._by_name: dict[str, list[str]] | None = None

    def _get(self, path: str) -> str | None:
        try:
            found = self.collection[path]
        except Exception:  # KeyError, or an alias that cannot be resolved
            return None
        if isinstance(found, griffe.Alias):
            try:
                return found.final_target.path
            except Exception:
                return found.target_path
        return found.path

    def _names(self) -> dict[str, list[str]]:
        if self._by_name is None:
            self._by_name = {}
            for module in list(self.collection.members.values()):
                for obj in _walk(module):
                    self._by_name.setdefault(obj.name, []).append(obj.path)
        return self._by_name

    def resolve(self, target: str, obj: griffe.Object) -> str:
        module = obj.module
        if target.startswith("."):
            stripped = target.lstrip(".")
            scope = module if module.is_package else module.parent
            for _ in range(len(target) - len(stripped) - 1):
                scope = scope.parent if scope is not None and scope.parent else scope
            while scope is not None:
                found = self._get(f"{scope.path}.{stripped}")
                if found:
                    return found
                scope = scope.parent
            return stripped
        head, _, tail = target.partition(".")
        scopes = [obj if obj.is_class else obj.parent, module]
        for scope in scopes:
            if scope is not None and head in scope.members:
                base = self._get(scope.members[head].path) or scope.members[head].path
                member = scope.members[head]
                if isinstance(member, griffe.Alias):
                    base = self._get(member.target_path) or member.target_path
                return f"{base}.{tail}" if tail else base
        if head == "tmeasy_sym" and tail in self.face:
            return f"{self.face[tail]}.{tail}"
        if "." not in target and target in self.face:
            return f"{self.face[target]}.{target}"
        if "." in target:
            return self._get(target) or target
        paths = self._names().get(target, [])
        return paths[0] if len(paths) == 1 else target


def _walk(obj: griffe.Object):
    for member in list(obj.members.values()):
        if isinstance(member, griffe.Alias):
            continue
        yield member
        yield from _walk(member)


def _face(pkg: griffe.Module) -> dict[str, str]:
    """tmeasy_sym's public names -> defining module (its ``_FACE`` map, read statically)."""
    try:
        value = pkg.members["_FACE"].value
    except (KeyError, AttributeError):
        return {}
    pairs = re.findall(r"'(\w+)'\s*:\s*'([\w.]+)'", str(value).replace('"', "'"))
    return dict(pairs)


def roles_as_links(text: str, obj: griffe.Object, resolver: _Resolver) -> str:
    """The docstring with every Sphinx role replaced by an (optional) cross-reference."""

    def link(match: re.Match) -> str:
        body = match["body"].strip()
        title = None
        explicit = re.match(r"^(?P<title>.+?)\s*<(?P<target>[^<>]+)>$", body)
        if explicit:
            title, body = explicit["title"], explicit["target"]
        no_link = body.startswith("!")
        short = body.startswith("~")
        target = body.lstrip("!~")
        if title is None:
            title = target.rsplit(".", 1)[-1] if short else target.lstrip(".")
        code = f"<code>{html.escape(title)}</code>"
        if no_link:
            return code
        identifier = html.escape(resolver.resolve(target, obj), quote=True)
        return f'<autoref identifier="{identifier}" optional>{code}</autoref>'

    return ROLE.sub(link, text)


class ProjectDocstrings(griffe.Extension):
    """Sphinx roles as links, and prose in item sections as descriptions, for every object."""

    def __init__(self) -> None:
        self.face: dict[str, str] = {}

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any):
        if pkg.name == "tmeasy_sym":
            self.face = _face(pkg)
        resolver = _Resolver(loader.modules_collection, self.face)
        for obj in [pkg, *_walk(pkg)]:
            if obj.docstring is None:
                continue
            # "text::" before a literal block is "text:" (reStructuredText).
            value = re.sub(r"(?<=\S)::$", ":", obj.docstring.value, flags=re.M)
            value = sections_as_written(value)
            obj.docstring.value = roles_as_links(value, obj, resolver)

"""tmeasy-sym's native tire file format (TOML).

A file holds one tire::

    format = "tmeasy-sym tire"
    version = 1

    [tire]
    name = "paper"
    FzN = 3790.3...  # [N] nominal wheel load
    ...

The keys of ``[tire]`` are exactly the field names of
:class:`~tmeasy_sym.params.parameters.TireParameters`; fields that are ``None`` are
left out.  Floats are written in Python's shortest round-trip form, so
``read_toml(write_toml(tire))`` gives back an equal tire.  Unknown keys, a
wrong ``format`` or ``version`` are errors.
"""

from __future__ import annotations

import tomllib
from collections.abc import Collection
from dataclasses import MISSING, fields
from pathlib import Path
from typing import Any

import tomli_w

from ..errors import ParameterFileError
from ..files import atomic_write, read_text_file
from .parameters import TireParameters

FORMAT = "tmeasy-sym tire"
VERSION = 1

_TEXT_FIELDS = ("name", "source", "shape", "repair", "convention")


def tire_to_dict(tire: TireParameters) -> dict[str, Any]:
    """The ``[tire]`` table: field name -> value, ``None`` fields left out.

    Parameters
    ----------
    tire : TireParameters
        The tire to convert.

    Returns
    -------
    dict
        Strings for the text fields, Python floats (units as in
        ``TireParameters``) for the numbers, in field declaration order.
    """
    table: dict[str, Any] = {}
    for name in TireParameters.field_names():
        value = getattr(tire, name)
        if value is None or (name == "assumed" and not value):
            continue
        if name == "assumed":  # bore-torque block: the names of the assumed values
            table[name] = list(value)
            continue
        table[name] = value if name in _TEXT_FIELDS else float(value)
    return table


def tire_from_dict(table: dict[str, Any], *, file: str = "<dict>") -> TireParameters:
    """Build a tire from a ``[tire]`` table as :func:`tire_to_dict` writes it.

    Parameters
    ----------
    table : dict
        Field name -> value.  Integers are accepted for numeric fields.
    file : str, optional
        Name used in error messages.

    Raises
    ------
    ParameterFileError
        A key is not a field of ``TireParameters``, or a text field is not a
        string.
    ParameterError
        A value breaks a rule of the model (from ``TireParameters``).
    """
    known = TireParameters.field_names()
    for key, value in table.items():
        if key not in known:
            raise ParameterFileError(
                f"{file}: [tire] {key} = {value!r}: unknown key; the keys are the fields"
                f" of TireParameters: {', '.join(known)}"
            )
        if key in _TEXT_FIELDS and not isinstance(value, str):
            raise ParameterFileError(f"{file}: [tire] {key} = {value!r}: expected a string")
        if key == "assumed" and not (
            isinstance(value, list) and all(isinstance(v, str) for v in value)
        ):
            raise ParameterFileError(f"{file}: [tire] {key} = {value!r}: expected a list of names")
    require_keys(TireParameters, table, file=file, table_name="tire")
    values = {
        k: v if k in _TEXT_FIELDS else file_number(file, "tire", k, v) for k, v in table.items()
    }
    if "assumed" in table:
        values["assumed"] = tuple(table["assumed"])
    return TireParameters(**values)


def require_keys(cls: type, table: dict[str, Any], *, file: str, table_name: str = "") -> None:
    """Refuse a table that misses a field of ``cls`` without a default, naming them all.

    Raises
    ------
    ParameterFileError
        ``FILE: [tire] misses the required keys FxM, sxM (fields of TireParameters
        without a default)``.
    """
    missing = [
        f.name
        for f in fields(cls)
        if f.name not in table and f.default is MISSING and f.default_factory is MISSING
    ]
    if missing:
        keys = "key" if len(missing) == 1 else "keys"
        raise ParameterFileError(
            f"{file}: [{table_name}] misses the required {keys} {', '.join(missing)}"
            f" (fields of {cls.__name__} without a default)"
        )


def file_number(file: str, table: str, key: str, value: Any) -> Any:
    """An int of a file as a float; an int too large for a float is refused.

    Other values are returned as they are (the dataclass names a wrong type,
    NaN or inf as "must be a real number" or "must be finite").
    """
    if type(value) is int:
        try:
            return float(value)
        except OverflowError:
            raise ParameterFileError(
                f"{file}: [{table}] {key} = {str(value)[:12]}...:"
                " an integer too large for a number"
            ) from None
    return value


def read_toml(path: str | Path) -> TireParameters:
    """Read a tire from a tmeasy-sym TOML file.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    TireParameters
        The validated tire.

    Raises
    ------
    ParameterFileError
        Not TOML, wrong ``format``/``version``, a missing ``[tire]`` table or
        an unknown key; the message names the file and the key.
    ParameterError
        A value breaks a rule of the model.
    """
    table, file = read_table(path, fmt=FORMAT, version=VERSION, table="tire")
    return tire_from_dict(table, file=file)


def read_table(
    path: str | Path, *, fmt: str, version: int, table: str
) -> tuple[dict[str, Any], str]:
    """The ``[table]`` of a tmeasy-sym TOML file and the file's name, checked.

    The document must hold ``format = fmt``, ``version = version`` and the
    table, and nothing else (the tire and the vehicle files alike).

    Raises
    ------
    ParameterFileError
        Not TOML, another format or version, no such table, an unknown
        top-level key; the message names the file and the key.
    """
    file = str(path)
    text = read_text_file(path, f"{table} file")
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ParameterFileError(f"{file}: not a valid TOML file: {err}") from None
    except RecursionError:
        raise ParameterFileError(f"{file}: not a {table} file: nested too deeply") from None
    except ValueError as err:  # e.g. an integer of more than 4300 digits
        raise ParameterFileError(f"{file}: not a valid TOML file: {err}") from None
    for key, value in document.items():
        if key not in ("format", "version", table):
            raise ParameterFileError(
                f"{file}: {key} = {value!r}: unknown top-level key (expected format,"
                f" version and [{table}])"
            )
    if document.get("format") != fmt:
        raise ParameterFileError(f"{file}: format = {document.get('format')!r}: expected {fmt!r}")
    found = document.get("version")
    if type(found) is not int or found != version:
        raise ParameterFileError(f"{file}: version = {found!r}: expected {version}")
    body = document.get(table)
    if not isinstance(body, dict):
        raise ParameterFileError(f"{file}: {table} = {body!r}: expected a [{table}] table")
    return body, file


def write_toml(tire: TireParameters, path: str | Path, *, comment: str = "") -> None:
    """Write ``tire`` to ``path`` in the tmeasy-sym TOML format.

    Each key is followed by a comment with its unit and meaning, and
    ``; assumed`` for a field that ``tire.assumed`` names.  The file is
    written atomically (:func:`tmeasy_sym.files.atomic_write`).

    Parameters
    ----------
    tire : TireParameters
        The tire.
    path : str or Path
        The file to write (overwritten if it exists).
    comment : str, optional
        Text of a comment header (one ``#`` line per line of text), e.g. the
        origin and license of the values.
    """
    text = commented_document(
        tire_to_dict(tire),
        {f.name: f.metadata for f in fields(TireParameters)},
        title="TMeasy tire parameters, read by tmeasy_sym.params.io_toml.read_toml",
        fmt=FORMAT,
        version=VERSION,
        table="tire",
        comment=comment,
        assumed=tire.assumed,
    )
    with atomic_write(path) as handle:
        handle.write(text)


def commented_document(
    values: dict[str, Any],
    metadata: dict[str, Any],
    *,
    title: str,
    fmt: str,
    version: int,
    table: str,
    comment: str = "",
    assumed: Collection[str] = (),
) -> str:
    """A tmeasy-sym TOML document: ``comment`` as ``#`` lines, the ``title``
    line, ``format`` and ``version``, then ``[table]`` with one line per value,
    each followed by ``# [unit] meaning`` from its field's ``metadata`` and
    ``; assumed`` for a name in ``assumed``.  A value ``assumed`` (a list of
    names) is written on one line.  The tire and the vehicle writers share it.
    """
    header = [f"# {line}".rstrip() for line in comment.splitlines()]
    lines = [
        *header,
        *(["#"] if header else []),
        f"# {title}",
        tomli_w.dumps({"format": fmt, "version": version}).rstrip(),
        "",
        f"[{table}]",
    ]
    for key, value in values.items():
        if key == "assumed":  # one line, the names of the assumed values
            line = f"{key} = [{', '.join(tomli_w.dumps({'n': n})[4:].strip() for n in value)}]"
        else:
            line = tomli_w.dumps({key: value}).rstrip()
        unit, meaning = metadata[key].get("unit"), metadata[key].get("meaning", "")
        marker = "; assumed" if key in assumed else ""
        lines.append(f"{line}  # {f'[{unit}] ' if unit else ''}{meaning}{marker}")
    return "\n".join(lines) + "\n"

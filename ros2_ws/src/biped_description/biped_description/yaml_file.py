"""
Reading the YAML files the project is given.

Those are scenarios, sweep specs, robot parameter files, gait files, a run's parameter
files and a record's embedded metadata.

A file is read as YAML 1.2 (core schema) where PyYAML reads YAML 1.1, so ``1e9`` and
``.5`` are numbers and ``yes`` is text, whoever wrote it; a key given twice in one mapping
is refused instead of the second silently winning; and only a regular file of at most
:data:`MAX_FILE_BYTES`, in UTF-8, is read at all.

The work of reading is bounded by the file's size: before anything is built, anchors and
aliases are refused (an alias repeats a node without copying it, so a few kilobytes of
them make a structure no check could walk in time), as are nodes nested deeper than
:data:`MAX_DEPTH` and tags outside the core schema (``!!binary``, ``!!set``,
``!!timestamp``, ...); an explicit ``!!int``, ``!!float``, ``!!bool`` or ``!!null`` must
be written as the core schema writes that type (no ``1_0``, no ``1:30``, no digits of
other scripts such as ``٣``, no ``yes``).

Problems raise :class:`~biped_description.fields.FieldError` without the file's name, which
the caller puts in front.
"""
from __future__ import annotations

import os
from pathlib import Path
import re
import stat

from biped_description.fields import FieldError, printable, shown
import yaml

#: Files larger than this [bytes] are refused unread. A scenario at its caps written out in
#: full precision takes about 100 kB; what parsing one at the cap costs: docs/performance.md.
MAX_FILE_BYTES = 256 * 1024


#: Deeper nesting than this is refused: no file of the project nests more than 5 levels.
MAX_DEPTH = 32

#: The tags a file may give explicitly (``!!str`` ...), or none at all.
CORE_TAGS = frozenset(f"tag:yaml.org,2002:{name}" for name in
                      ("null", "bool", "int", "float", "str", "seq", "map"))

#: What the core schema writes as an integer, a float, a boolean and null. ASCII only:
#: Python's int() and float() also take other scripts' digits and underscores.
_INTEGER = re.compile(r"[-+]?(?:[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)", re.ASCII)
_FLOAT = re.compile(r"[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                    r"|[-+]?\.(?:inf|Inf|INF)|\.nan|\.NaN|\.NAN", re.ASCII)
_BOOLEANS = {"true": True, "True": True, "TRUE": True,
             "false": False, "False": False, "FALSE": False}
_NULL = re.compile(r"~|null|Null|NULL|")


def _refuse(node, text: str, what: str):
    mark = node.start_mark
    raise FieldError(f"line {mark.line + 1}, column {mark.column + 1}: {printable(text)} is "
                     f"not {what}")


def _integer(loader, node) -> int:
    text = loader.construct_scalar(node)
    if not _INTEGER.fullmatch(text):
        _refuse(node, text, "an integer")
    sign = -1 if text[:1] == "-" else 1
    digits = text[1:] if text[:1] in ("-", "+") else text
    if digits[:2] in ("0x", "0o"):
        return sign * int(digits[2:], 16 if digits[1] == "x" else 8)
    if len(digits) > 4000:
        # Python will not parse this many decimal digits; a number of the same size is
        # as far outside every range and keeps the message about the field.
        return sign * 10 ** (len(digits) - 1)
    return sign * int(digits, 10)


def _float(loader, node) -> float:
    text = loader.construct_scalar(node)
    if not _FLOAT.fullmatch(text):
        _refuse(node, text, "a number")
    if text[-3:].lower() in ("inf", "nan"):
        return float(text.replace(".", ""))
    return float(text)


def _boolean(loader, node) -> bool:
    text = loader.construct_scalar(node)
    if text not in _BOOLEANS:
        _refuse(node, text, "true or false")
    return _BOOLEANS[text]


def _null(loader, node) -> None:
    text = loader.construct_scalar(node)
    if not _NULL.fullmatch(text):
        _refuse(node, text, "null")
    return None


#: libyaml's parser where PyYAML was built with it: several times faster than PyYAML's own
#: on a file at the size cap (docs/performance.md, "Choices measured").
_BASE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class Yaml12Loader(_BASE_LOADER):
    """
    A loader of YAML 1.2 (core schema), where PyYAML reads YAML 1.1.

    ``1e9`` and ``.5`` are floats, ``012`` is twelve, ``yes``, ``on`` and ``2024-01-01`` are
    text; and a key given twice in one mapping is refused instead of the second silently
    winning. Anchors, aliases, deep nesting and other tags are refused by :func:`parse`,
    which checks the document's events before this loader builds anything from them.
    """

    def construct_mapping(self, node, deep=False):
        first_seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                first = first_seen.setdefault(key, key_node)
            except TypeError:
                continue    # an unhashable key: the base class says so
            if first is not key_node:
                raise FieldError(f"{printable(key) if isinstance(key, str) else shown(key)}: "
                                 f"duplicate key on line {key_node.start_mark.line + 1} "
                                 f"(first on line {first.start_mark.line + 1})")
        return super().construct_mapping(node, deep)


Yaml12Loader.yaml_implicit_resolvers = {}
for _tag, _pattern, _first in (
        ("null", r"~|null|Null|NULL|", ["~", "n", "N", ""]),
        ("bool", r"true|True|TRUE|false|False|FALSE", list("tTfF")),
        ("int", r"[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+", list("-+0123456789")),
        ("float", r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?"
                  r"|[-+]?\.(inf|Inf|INF)|\.nan|\.NaN|\.NAN", list("-+.0123456789"))):
    Yaml12Loader.add_implicit_resolver(f"tag:yaml.org,2002:{_tag}",
                                       re.compile(f"^(?:{_pattern})$"), _first)
for _tag, _constructor in (("int", _integer), ("float", _float), ("bool", _boolean),
                           ("null", _null)):
    Yaml12Loader.add_constructor(f"tag:yaml.org,2002:{_tag}", _constructor)


def read_text(path: str | Path) -> str:
    """Return the file's text; refuse it unread if it is not a regular file or too large."""
    try:
        # Non-blocking, so that opening a FIFO returns at once and is refused below.
        descriptor = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as err:
        raise FieldError(f"cannot open ({err.strerror})") from err
    try:
        mode = os.fstat(descriptor).st_mode
        if not stat.S_ISREG(mode):
            kind = ("a directory" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode)
                    else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode)
                    else "a socket" if stat.S_ISSOCK(mode) else "not a file")
            raise FieldError(f"not a regular file ({kind})")
        chunks, size = [], 0
        # Read to one byte past the cap: st_size may be 0 or stale (e.g. /proc files).
        while size <= MAX_FILE_BYTES:
            chunk = os.read(descriptor, MAX_FILE_BYTES + 1 - size)
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as err:
        raise FieldError(f"cannot read ({err.strerror})") from err
    finally:
        os.close(descriptor)
    if size > MAX_FILE_BYTES:
        raise FieldError(f"larger than the cap of {MAX_FILE_BYTES} bytes")
    content = b"".join(chunks)
    try:
        return content.decode("utf-8")
    except UnicodeDecodeError as err:
        raise FieldError(f"not UTF-8 text (byte 0x{content[err.start]:02x} at offset "
                         f"{err.start})") from None


def _check_events(text: str) -> None:
    """
    Refuse anchors, aliases, nesting deeper than MAX_DEPTH and tags outside the core schema.

    Only the parser's events are read, one at a time: nothing is composed or built, so a
    bomb costs no more than its text.
    """
    depth = 0
    for event in yaml.parse(text, Loader=Yaml12Loader):
        if isinstance(event, (yaml.CollectionEndEvent, yaml.DocumentEndEvent,
                              yaml.StreamEndEvent)):
            depth -= isinstance(event, yaml.CollectionEndEvent)
            continue
        if not isinstance(event, yaml.NodeEvent):
            continue
        mark = event.start_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}"
        if isinstance(event, yaml.AliasEvent) or event.anchor is not None:
            kind = "alias" if isinstance(event, yaml.AliasEvent) else "anchor"
            sigil = "*" if kind == "alias" else "&"
            raise FieldError(f"{where}: the {kind} {sigil}{printable(event.anchor, 40)} is "
                             "refused: anchors and aliases are not accepted, write the value "
                             "out in full")
        if event.tag is not None and event.tag != "!" and event.tag not in CORE_TAGS:
            raise FieldError(f"{where}: the tag {printable(event.tag, 60)} is refused: only "
                             "the core schema's (!!str, !!int, !!float, !!bool, !!null, "
                             "!!seq, !!map) are accepted")
        if isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > MAX_DEPTH:
                raise FieldError(f"{where}: nested more than {MAX_DEPTH} levels deep")


def parse(text: str):
    """Return the document in ``text``, read as YAML 1.2."""
    try:
        _check_events(text)
        return yaml.load(text, Loader=Yaml12Loader)
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        what = "; ".join(part for part in (err.context, err.problem) if part)
        raise FieldError(f"not valid YAML: {where}{what}") from None
    except yaml.reader.ReaderError as err:
        # libyaml counts the position in bytes of UTF-8, PyYAML in characters.
        counted = text.encode() if _BASE_LOADER is not yaml.SafeLoader else text
        line = counted.count(b"\n" if isinstance(counted, bytes) else "\n", 0,
                             err.position) + 1
        raise FieldError(f"not valid YAML: line {line}: character #x{err.character:04x} "
                         "is not allowed") from None
    except yaml.YAMLError as err:
        raise FieldError(f"not valid YAML: {' '.join(str(err).split())}") from None
    except RecursionError:
        raise FieldError("not valid YAML: nested too deeply") from None


def read_yaml(path: str | Path):
    """Return the document in the file at ``path`` (None if it holds none)."""
    return parse(read_text(path))

"""
Checks of the fields of a parsed YAML file (a robot parameter file, a scenario).

Each check returns the value in its checked form or raises :class:`FieldError` with one
line naming the field and the problem; the file's reader puts the file's name in front.
Numbers carry their unit; ``[a, b]`` includes its ends, ``(a, b]`` excludes ``a``. A
boolean is not a number and every number must be finite.
"""
from __future__ import annotations

import math
import reprlib


class FieldError(ValueError):
    """A field of a file is malformed; the message names the field and the problem."""


#: Bounded renderings: YAML aliases can make a small file a structure whose full repr()
#: would not fit in memory.
_BRIEF = reprlib.Repr()
_BRIEF.maxlevel, _BRIEF.maxlist, _BRIEF.maxdict = 3, 4, 4
_BRIEF.maxstring, _BRIEF.maxother = 50, 50


def shown(value) -> str:
    """Return a short rendering of any value for a message."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10 ** 15:
        # Counted without str(), which refuses integers of more than 4300 digits.
        magnitude = abs(value)
        digits = int(magnitude.bit_length() * math.log10(2))
        while 10 ** digits <= magnitude:
            digits += 1
        while 10 ** (digits - 1) > magnitude:
            digits -= 1
        return f"an integer of {digits} digits"
    try:
        text = _BRIEF.repr(value)
    except ValueError:      # an integer of more than 4300 digits inside a list
        text = f"a {type(value).__name__}"
    return text if len(text) <= 60 else text[:57] + "..."


#: A message lists at most this many unknown fields; the rest are counted.
MAX_LISTED = 5


def printable(text, limit: int = 60) -> str:
    """
    Return ``text`` escaped and cut for a one-line message.

    Control characters, line breaks and other characters that are not printable are
    written as Python escapes, so that a value or a key cannot move the cursor or start a
    line of its own; more than ``limit`` characters are cut.
    """
    text = text if isinstance(text, str) else shown(text)
    escaped = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text[:limit])
    return escaped if len(text) <= limit else f"{escaped}... ({len(text)} characters)"


def listed(names, limit: int = MAX_LISTED) -> str:
    """Return ``names`` as ``a, b, c`` with each escaped; past ``limit``, a count of the rest."""
    names = list(names)
    shown_names = ", ".join(printable(name, 40) for name in names[:limit])
    return shown_names + (f" and {len(names) - limit} more" if len(names) > limit else "")


def interval(low: float, high: float, unit: str, low_open: bool = False) -> str:
    """``[low, high] unit``; an infinite end is open."""
    opening = "(" if low_open or low == -math.inf else "["
    closing = ")" if high == math.inf else "]"
    return f"{opening}{low:g}, {high:g}{closing} {unit}".rstrip()


def number(value, field: str, low: float = -math.inf, high: float = math.inf,
           unit: str = "", low_open: bool = False, label: str = "") -> float:
    """
    Return ``value`` as a float if it is a finite number in [low, high].

    The range is (low, high] if low_open; label: which of a pair it is (``x``, ``t``, ...).
    """
    where = f"{field}: {label}:" if label else f"{field}:"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise FieldError(f"{where} expected a number{f' [{unit}]' if unit else ''}, got "
                         f"{shown(value)}")
    if isinstance(value, float) and not math.isfinite(value):
        raise FieldError(f"{where} expected a finite number, got {value}")
    # int and float compare exactly, so an integer too large for a float is no error here.
    if value < low or (low_open and value == low) or value > high:
        text = shown(value) if isinstance(value, int) else f"{value:g}"
        if unit and (text[0].isdigit() or text[0] == "-"):
            text += f" {unit}"
        raise FieldError(f"{field}: {label + ' = ' if label else ''}{text} is outside "
                         f"{interval(low, high, unit, low_open)}")
    return float(value)


def required(section: dict, key: str, where: str = ""):
    """``section[key]``; where: the section's field name and a dot, e.g. ``leader.``."""
    if key not in section:
        raise FieldError(f"{where}{key}: missing")
    return section[key]


def number_field(section: dict, key: str, where: str, *limits, **options) -> float:
    """
    Return the number ``section[key]``, which must be there.

    Limits and options are as ``number``'s.
    """
    return number(required(section, key, where), f"{where}{key}", *limits, **options)


def mapping(value, field: str) -> dict:
    if not isinstance(value, dict):
        raise FieldError(f"{field}: expected a mapping, got {shown(value)}")
    return value


def items(value, field: str, fewest: int, most: int, what: str) -> list:
    """Return a list of ``fewest`` to ``most`` entries; what: how to call them in a message."""
    if not isinstance(value, list):
        raise FieldError(f"{field}: expected a list of {what}, got {shown(value)}")
    if not fewest <= len(value) <= most:
        raise FieldError(f"{field}: expected {fewest} to {most} {what}, got {len(value)}")
    return value


def pair(value, field: str, labels: tuple, limits: tuple,
         low_open: bool = False) -> tuple[float, float]:
    """Return [a, b] with a and b each a number within its (low, high, unit)."""
    if not isinstance(value, list) or len(value) != 2:
        raise FieldError(f"{field}: expected [{', '.join(labels)}], got {shown(value)}")
    first, second = (number(v, field, *limit, low_open=low_open, label=label)
                     for v, label, limit in zip(value, labels, limits))
    return first, second


def vector(value, field: str, count: int, low: float = -math.inf, high: float = math.inf,
           unit: str = "", low_open: bool = False) -> tuple[float, ...]:
    """Return a list of ``count`` numbers, each within [low, high]."""
    if not isinstance(value, list) or len(value) != count:
        raise FieldError(f"{field}: expected a list of {count} numbers"
                         f"{f' [{unit}]' if unit else ''}, got {shown(value)}")
    return tuple(number(v, f"{field}[{i}]", low, high, unit, low_open)
                 for i, v in enumerate(value))


def unknown(section: dict, allowed, where: str) -> None:
    """Refuse the fields of ``section`` not in ``allowed``; where: the section's name."""
    extra = sorted(key if isinstance(key, str) else shown(key)
                   for key in section if key not in allowed)
    if extra:
        raise FieldError(f"{where or 'top level'}: unknown field(s) {listed(extra)}")

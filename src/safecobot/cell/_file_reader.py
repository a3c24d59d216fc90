"""Typed reads of one table of a decoded cell file, each error one line naming the file, key and value.

A :class:`Reader` wraps one TOML table (a dict from :mod:`tomllib`) at a location such as
``[task.path]`` or ``[task.path].segments[2]``; its getters check type, range and unit and raise
:class:`~safecobot.errors.ConfigurationError` with ``FILE: [table].key = VALUE: what is allowed``.
Unknown keys are refused when the reader is made, so a misspelt key is named before anything else.
"""

from __future__ import annotations

import datetime
import json
import math
from collections.abc import Sequence
from typing import Any, NoReturn

from ..errors import ConfigurationError

#: Marks a key without a default: it must be given.
REQUIRED: Any = object()

_SHOW_MAX = 80  # characters of a value quoted in a message


def show(value: Any) -> str:
    """``value`` as TOML writes it (strings quoted, booleans lower case), shortened to one readable line."""
    text = _toml_text(value)
    return text if len(text) <= _SHOW_MAX else text[: _SHOW_MAX - 3] + "..."


def _toml_text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_text(v)}" for k, v in value.items()) + " }" if value else "{}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_text(v) for v in value) + "]"
    if isinstance(value, (datetime.date, datetime.time)):
        return value.isoformat()
    return repr(value)


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    return "a date or time"


class Reader:
    """One table of a cell file at ``where`` (e.g. ``"[robot]"``) in ``source`` (the file's name).

    ``allowed``: the keys this table may hold; any other key raises at once.
    """

    def __init__(self, data: Any, where: str, source: str, allowed: Sequence[str]) -> None:
        self.where, self.source, self.allowed = where, source, tuple(allowed)
        if not isinstance(data, dict):
            self._fail_here(f"= {show(data)}: must be a table (keys {', '.join(self.allowed)})")
        self.data = data
        for key in data:
            if key not in self.allowed:
                self.fail(key, f"unknown key; {where} takes {', '.join(self.allowed)}")

    # ------------------------------------------------------------------ messages
    def at(self, key: str) -> str:
        """The location of ``key``: ``[task.path].speed``; an index as ``segments[2]``."""
        return f"{self.where}.{key}" if self.where else key

    def fail(self, key: str, message: str) -> NoReturn:
        """Raise for the value of ``key``: ``FILE: [table].key = VALUE: message``."""
        if key in self.data:
            raise ConfigurationError(f"{self.source}: {self.at(key)} = {show(self.data[key])}: {message}")
        raise ConfigurationError(f"{self.source}: {self.at(key)}: {message}")

    def _fail_here(self, message: str) -> NoReturn:
        raise ConfigurationError(f"{self.source}: {self.where} {message}")

    def has(self, key: str) -> bool:
        return key in self.data

    def _value(self, key: str, default: Any, what: str) -> Any:
        if key in self.data:
            return self.data[key]
        if default is REQUIRED:
            raise ConfigurationError(f"{self.source}: {self.at(key)} is missing: give {what}")
        return default

    # ------------------------------------------------------------------ scalars
    def number(
        self,
        key: str,
        default: Any = REQUIRED,
        *,
        unit: str = "",
        low: float | None = None,
        high: float | None = None,
        low_open: bool = False,
        high_open: bool = False,
    ) -> Any:
        """A finite number (int or float in the file, float here) within the given bounds."""
        allowed = _number_text(unit, low, high, low_open, high_open)
        value = self._value(key, default, allowed)
        if key not in self.data:
            return value
        return self._check_number(key, value, allowed, low, high, low_open, high_open)

    def _check_number(self, key, value, allowed, low, high, low_open, high_open, index: str = "") -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self._fail_item(key, index, value, f"must be {allowed}, not {_type_name(value)}")
        x = float(value)
        if not math.isfinite(x):
            self._fail_item(key, index, value, f"must be {allowed} (finite)")
        below = low is not None and (x <= low if low_open else x < low)
        above = high is not None and (x >= high if high_open else x > high)
        if below or above:
            self._fail_item(key, index, value, f"must be {allowed}")
        return x

    def _fail_item(self, key: str, index: str, value: Any, message: str) -> NoReturn:
        if not index:
            self.fail(key, message)
        raise ConfigurationError(f"{self.source}: {self.at(key)}{index} = {show(value)}: {message}")

    def integer(self, key: str, default: Any = REQUIRED, *, choices: Sequence[int] | None = None) -> Any:
        allowed = "an integer" if choices is None else "one of " + ", ".join(str(c) for c in choices)
        value = self._value(key, default, allowed)
        if key not in self.data:
            return value
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"must be {allowed}, not {_type_name(value)}")
        if choices is not None and value not in choices:
            self.fail(key, f"must be {allowed}")
        return int(value)

    def boolean(self, key: str, default: Any = REQUIRED) -> Any:
        value = self._value(key, default, "true or false")
        if key in self.data and not isinstance(value, bool):
            self.fail(key, f"must be true or false, not {_type_name(value)}")
        return value

    def string(self, key: str, default: Any = REQUIRED, *, choices: Sequence[str] | None = None) -> Any:
        allowed = "a string" if choices is None else "one of " + ", ".join(json.dumps(c) for c in choices)
        value = self._value(key, default, allowed)
        if key not in self.data:
            return value
        if not isinstance(value, str):
            self.fail(key, f"must be {allowed}, not {_type_name(value)}")
        if choices is not None and value not in choices:
            self.fail(key, f"must be {allowed}")
        return value

    # ------------------------------------------------------------------ arrays
    def vector(self, key: str, size: int, default: Any = REQUIRED, *, unit: str = "", what: str = "") -> Any:
        """``size`` finite numbers as a tuple of floats (``what`` names them, e.g. "x, y, z")."""
        allowed = f"an array of {size} numbers" + (f" ({what})" if what else "") + (f" [{unit}]" if unit else "")
        value = self._value(key, default, allowed)
        if key not in self.data:
            return value
        return self.vector_of(key, value, size, allowed)

    def vector_of(self, key: str, value: Any, size: int, allowed: str, index: str = "") -> tuple[float, ...]:
        """Check ``value`` (the item ``index`` of ``key``, e.g. ``"[1]"``) as ``size`` finite numbers."""
        if not isinstance(value, list) or len(value) != size:
            got = f"{len(value)} items" if isinstance(value, list) else _type_name(value)
            self._fail_item(key, index, value, f"must be {allowed}, not {got}")
        out = []
        for i, x in enumerate(value):
            out.append(self._check_number(key, x, "a finite number", None, None, False, False, f"{index}[{i}]"))
        return tuple(out)

    def array(self, key: str, default: Any = REQUIRED, *, what: str = "an array") -> Any:
        value = self._value(key, default, what)
        if key in self.data and not isinstance(value, list):
            self.fail(key, f"must be {what}, not {_type_name(value)}")
        return value

    # ------------------------------------------------------------------ tables
    def table(self, key: str, allowed: Sequence[str], *, required: str = "") -> Reader | None:
        """The sub-table ``key`` (``[where.key]``), or None when absent (``required``: then say what it needs)."""
        if key not in self.data:
            if required:
                raise ConfigurationError(f"{self.source}: {self.sub(key)} is missing: {required}")
            return None
        return Reader(self.data[key], self.sub(key), self.source, allowed)

    def sub(self, key: str) -> str:
        """The header of sub-table ``key``: ``[twin]`` + ``layout`` -> ``[twin.layout]``; at the top: ``[key]``."""
        if not self.where:
            return f"[{key}]"
        if self.where.startswith("[") and self.where.endswith("]"):
            return f"{self.where[:-1]}.{key}]"
        return self.at(key)

    def tables(self, key: str, item_keys: Sequence[str], *, what: str) -> list[Reader]:
        """An array of tables (``[[where.key]]`` or an inline array of ``{...}``) whose items may hold
        ``item_keys``; absent: an empty list."""
        items = self.array(key, [], what=f"an array of tables ({what})")
        readers = []
        for i, item in enumerate(items):
            where = f"{self.at(key)}[{i}]"
            if not isinstance(item, dict):
                raise ConfigurationError(f"{self.source}: {where} = {show(item)}: must be a table ({what})")
            readers.append(Reader(item, where, self.source, item_keys))
        return readers


def _number_text(unit: str, low, high, low_open: bool, high_open: bool) -> str:
    u = f" {unit}" if unit else ""
    if low is not None and high is not None:
        return f"a number in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}{u}"
    if low is not None:
        return f"a number {'>' if low_open else '>='} {low:g}{u}"
    if high is not None:
        return f"a number {'<' if high_open else '<='} {high:g}{u}"
    return f"a number{u}"


__all__ = ["REQUIRED", "Reader", "show"]

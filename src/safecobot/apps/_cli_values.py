"""The values of ``safecobot`` options: one parser per kind of value, each checking type, range and unit.

Each function takes the text given on the command line and returns the value, or raises
``argparse.ArgumentTypeError`` with a message that says what is allowed (with the unit) and what was
given; the parser turns it into one line naming the option and exit code 2. Only the standard
library is imported here, so ``--help`` and argument errors answer at once.
"""

from __future__ import annotations

import argparse
import importlib.util
import ipaddress
import math
import os
from collections.abc import Callable
from pathlib import Path

from ..errors import ConfigurationError

#: Largest seed: every random generator of the project takes a 32-bit unsigned seed.
SEED_MAX = 2**32 - 1


def _fail(message: str) -> argparse.ArgumentTypeError:
    return argparse.ArgumentTypeError(message)


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise _fail(f"must be {what}, got {text!r}") from None
    if not math.isfinite(value):
        raise _fail(f"must be {what} (finite), got {text!r}")
    return value


def _integer(text: str, what: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise _fail(f"must be {what}, got {text!r}") from None


def seed(text: str) -> int:
    """A seed: an integer in 0 .. 2**32 - 1."""
    value = _integer(text, f"an integer in 0..{SEED_MAX}")
    if not 0 <= value <= SEED_MAX:
        raise _fail(f"must be an integer in 0..{SEED_MAX}, got {text!r}")
    return value


def port(text: str) -> int:
    """A TCP port: an integer in 0..65535 (0: any free port, chosen when the server starts)."""
    value = _integer(text, "an integer in 0..65535 (0: any free port)")
    if not 0 <= value <= 65535:
        raise _fail(f"must be an integer in 0..65535 (0: any free port), got {text!r}")
    return value


def host(text: str) -> str:
    """An address to listen on: an IPv4 or IPv6 address, or ``localhost``."""
    value = text.strip()
    if value == "localhost":
        return value
    try:
        ipaddress.ip_address(value)
    except ValueError:
        raise _fail(f"must be an IP address (e.g. 127.0.0.1, 0.0.0.0, ::1) or localhost, got {text!r}") from None
    return value


def in_range(
    low: float, high: float | None, unit: str, *, low_open: bool = False, what: str = "a number"
) -> Callable[[str], float]:
    """A parser of a finite number in [low, high] (``low_open``: (low, high]; ``high`` None: no upper bound)."""
    left = "(" if low_open else "["
    span = f"{left}{low:g}, {high:g}]" if high is not None else None
    allowed = f"{what} in {span} {unit}" if span else f"{what} {'>' if low_open else '>='} {low:g} {unit}"

    def parse(text: str) -> float:
        value = _number(text, allowed)
        if (value <= low if low_open else value < low) or (high is not None and value > high):
            raise _fail(f"must be {allowed}, got {text!r}")
        return value

    parse.__name__ = f"number in {span or allowed}"
    return parse


#: A duration [s]: finite and > 0.
duration = in_range(0.0, None, "s", low_open=True, what="a duration")


def choice(*allowed: str) -> Callable[[str], str]:
    """A parser that accepts one of ``allowed`` exactly."""

    def parse(text: str) -> str:
        if text not in allowed:
            raise _fail(f"must be one of {', '.join(allowed)}; got {text!r}")
        return text

    parse.__name__ = "choice"
    return parse


def int_choice(*allowed: int) -> Callable[[str], int]:
    """A parser of an integer that must be one of ``allowed``."""
    names = " or ".join(str(a) for a in allowed)

    def parse(text: str) -> int:
        value = _integer(text, names)
        if value not in allowed:
            raise _fail(f"must be {names}, got {text!r}")
        return value

    parse.__name__ = "choice"
    return parse


#: Port of the KUKA Sunrise Toolbox server (``MatlabToolboxServer``) when ``--kst`` names none.
KST_DEFAULT_PORT = 30001


def parse_kst_address(text: str) -> tuple[str, int]:
    """``"HOST"``, ``"HOST:PORT"``, ``"[IPv6]:PORT"`` or a bare IPv6 address -> (host, port).

    The port defaults to :data:`KST_DEFAULT_PORT` (30001); a malformed address raises ConfigurationError.
    """
    if not isinstance(text, str) or not text.strip():
        raise ConfigurationError(f"--kst must be HOST or HOST:PORT (e.g. 172.31.1.147:30001), got {text!r}")
    text = text.strip()
    port_text = None
    if text.startswith("["):
        host, sep, rest = text[1:].partition("]")
        if not sep or (rest and not rest.startswith(":")):
            raise ConfigurationError(f"--kst: an IPv6 address with a port is written [ADDRESS]:PORT, got {text!r}")
        port_text = rest[1:] if rest else None
    elif text.count(":") == 1:
        host, port_text = text.split(":")
    else:
        host = text  # a host name, an IPv4 address, or a bare IPv6 address
    if not host:
        raise ConfigurationError(f"--kst: the host is missing in {text!r}")
    if port_text is None:
        return host, KST_DEFAULT_PORT
    if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise ConfigurationError(f"--kst: the port must be an integer in 1..65535, got {port_text!r} in {text!r}")
    return host, int(port_text)


def kst_address(text: str) -> str:
    """``--kst HOST[:PORT]``: checked with :func:`parse_kst_address`, returned as given."""
    try:
        parse_kst_address(text)
    except ConfigurationError as exc:
        raise _fail(str(exc).removeprefix("--kst: ").removeprefix("--kst ")) from None
    return text


def _creatable(path: Path, what: str) -> None:
    """Refuse a path whose nearest existing ancestor is not a writable folder."""
    parent = path
    while not parent.exists():
        if parent.parent == parent:
            break
        parent = parent.parent
    if parent.exists() and not parent.is_dir():
        raise _fail(f"cannot create {what} {str(path)!r}: {str(parent)!r} is a file")
    if parent.exists() and not os.access(parent, os.W_OK | os.X_OK):
        raise _fail(f"cannot create {what} {str(path)!r}: {str(parent)!r} is not writable")


def output_folder(text: str) -> Path:
    """A folder for outputs: an existing writable folder, or one that can be created."""
    if not text.strip():
        raise _fail("must be a folder, got an empty name")
    path = Path(text)
    if path.exists():
        if not path.is_dir():
            raise _fail(f"must be a folder, {text!r} is a file")
        if not os.access(path, os.W_OK | os.X_OK):
            raise _fail(f"must be a writable folder, {text!r} is not writable")
        return path
    _creatable(path, "the folder")
    return path


def readable_file(text: str) -> Path:
    """An existing, readable file."""
    path = Path(text)
    if not path.exists():
        raise _fail(f"no such file: {text!r}")
    if not path.is_file():
        raise _fail(f"must be a file, {text!r} is a folder")
    if not os.access(path, os.R_OK):
        raise _fail(f"cannot read {text!r} (permission denied)")
    return path


def file_to_load_or_write(text: str) -> Path:
    """A file read if it exists (then it must be readable) and written otherwise (its folder must be creatable)."""
    if not text.strip():
        raise _fail("must be a file name, got an empty name")
    path = Path(text)
    if path.exists():
        return readable_file(text)
    _creatable(path.parent, "the folder of")
    return path


def packaged_cells() -> tuple[str, ...]:
    """Names of the cell files shipped in ``safecobot.cell`` (found without importing it: it loads numpy)."""
    spec = importlib.util.find_spec("safecobot.cell")
    folders = [] if spec is None or spec.submodule_search_locations is None else spec.submodule_search_locations
    return tuple(sorted(p.stem for folder in folders for p in (Path(folder) / "cells").glob("*.toml")))


def cell_file(text: str) -> str:
    """``CELL``: a cell file (an existing, readable file, e.g. ``my-cell.toml``) or the name of a packaged cell."""
    if not text.strip():
        raise _fail("must be a cell file (TOML) or a packaged cell, got an empty name")
    path = Path(text)
    if path.exists() or text.endswith(".toml") or os.sep in text or "/" in text:
        return str(readable_file(text))
    names = packaged_cells()
    if text not in names:
        raise _fail(f"must be a cell file (TOML) or a packaged cell ({', '.join(names)}); no file or cell {text!r}")
    return text


__all__ = [
    "SEED_MAX",
    "seed",
    "port",
    "host",
    "in_range",
    "duration",
    "choice",
    "int_choice",
    "output_folder",
    "readable_file",
    "file_to_load_or_write",
    "packaged_cells",
    "cell_file",
    "KST_DEFAULT_PORT",
    "parse_kst_address",
    "kst_address",
]

"""Checks of settings (config dataclasses, constructor options) for every layer.

A setting is given once, when a controller is built, so every way it can be wrong -- not a number,
NaN, out of range -- is a :class:`~safecobot.errors.ConfigurationError` naming the setting and what
is allowed (docs/errors.md).
"""

from __future__ import annotations

import math

import numpy as np

from .errors import ConfigurationError


def number(
    name: str,
    value: object,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    allow_inf: bool = False,
) -> float:
    """``value`` as a float within ``[low, high]`` (an open end with ``low_open`` / ``high_open``).

    Parameters
    ----------
    name : str
        How the message names the setting, e.g. ``"AvoidanceConfig.kp"``.
    value : object
        The setting; bools and strings are not numbers.
    low, high : float, optional
        Bounds (None: unbounded).
    allow_inf : bool
        Accept +-inf (a limit that is switched off); NaN is never accepted.

    Raises
    ------
    ConfigurationError
        Not a number, NaN, infinite (unless allowed) or out of range.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigurationError(f"{name} must be a number, got {type(value).__name__} {value!r}")
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise ConfigurationError(f"{name} must be finite, got {v}")
    below = low is not None and (v <= low if low_open else v < low)
    above = high is not None and (v >= high if high_open else v > high)
    if below or above:
        raise ConfigurationError(f"{name} must be {_range(low, high, low_open, high_open)}, got {v}")
    return v


def integer(name: str, value: object, *, low: int | None = None) -> int:
    """``value`` as an int >= ``low``; ConfigurationError for bools, floats and other types."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ConfigurationError(f"{name} must be an integer, got {type(value).__name__} {value!r}")
    if low is not None and value < low:
        raise ConfigurationError(f"{name} must be an integer >= {low}, got {value}")
    return int(value)


def choice(name: str, value: object, allowed: tuple[str, ...]) -> str:
    """``value`` if it is one of ``allowed``; ConfigurationError naming them otherwise."""
    if not isinstance(value, str) or value not in allowed:
        raise ConfigurationError(f"{name} must be one of {', '.join(map(repr, allowed))}, got {value!r}")
    return value


def array(name: str, value: object, shape: tuple[int | None, ...]) -> np.ndarray:
    """``value`` as a finite C-contiguous float64 array of ``shape`` (None = any size); ConfigurationError otherwise."""
    try:
        a = np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigurationError(f"{name} must be numeric array-like, got {type(value).__name__}") from None
    if a.ndim != len(shape) or any(s is not None and s != k for s, k in zip(shape, a.shape)):
        want = ", ".join("any" if s is None else str(s) for s in shape)
        raise ConfigurationError(f"{name} must have shape ({want}{',' if len(shape) == 1 else ''}), got {a.shape}")
    if not np.isfinite(a).all():
        raise ConfigurationError(f"{name} must be finite, got {a.tolist()}")
    return a


def _range(low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    if high is None:
        return f"{'>' if low_open else '>='} {low:g}"
    if low is None:
        return f"{'<' if high_open else '<='} {high:g}"
    return f"in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"


__all__ = ["array", "choice", "integer", "number"]

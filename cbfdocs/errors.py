"""One exception hierarchy for bad input, with messages that tell the user what to do.

Every check names the parameter, the value it got and the valid range, so the same text
reads well from Python and from the command line (where :mod:`cbfdocs.cli` prints it as
one line and exits with code 2).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "CbfdocsError",
    "DefectError",
    "InvalidParameterError",
    "InvalidShapeError",
    "NoDisplayError",
    "UnknownNameError",
    "check_choice",
    "check_finite_array",
    "check_in_range",
    "check_int",
    "check_positive",
    "shown",
]


class CbfdocsError(Exception):
    """Base class of every error :mod:`cbfdocs` raises on purpose."""


class InvalidParameterError(CbfdocsError, ValueError):
    """A parameter value outside its valid range (or NaN)."""


class InvalidShapeError(CbfdocsError, ValueError):
    """An array argument with the wrong shape or with non-finite entries."""


class DefectError(CbfdocsError, RuntimeError):
    """A result that correct code cannot produce (a non-finite state, a slack QP without
    solution): a bug to report, never the user's input. The message says where it arose."""


class NoDisplayError(CbfdocsError, RuntimeError):
    """``cbfdocs play`` cannot open a window here (no display, or a backend without one)."""


class UnknownNameError(CbfdocsError, KeyError):
    """A name (demo, parameter, solver) that is not one of the known choices."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


def shown(value: Any) -> str:
    """A value as a message shows it: numbers as the user typed them, not as NumPy reprs.

    Parameters
    ----------
    value : Any
        A number, NumPy scalar or array, sequence of them, or anything else.

    Returns
    -------
    str
        ``-2.0`` rather than ``np.float64(-2.0)``; ``(1.0, 2.0)`` for a pair; ``repr`` of
        anything that is not numeric (so a word keeps its quotes).
    """
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, tuple | list):
        inner = ", ".join(shown(v) for v in value)
        return f"({inner})" if isinstance(value, tuple) else f"[{inner}]"
    return repr(value)


def check_positive(name: str, value: Any, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a float, or raise if it is not a positive finite number.

    Parameters
    ----------
    name : str
        Parameter name, used in the message.
    value : Any
        The value to check.
    allow_zero : bool, optional
        Accept zero (the range becomes ``>= 0``).

    Returns
    -------
    float
        The checked value.

    Raises
    ------
    InvalidParameterError
        If ``value`` is not a number, is NaN or infinite, or is out of range.
    """
    bound = ">= 0" if allow_zero else "> 0"
    number = _as_float(name, value, f"a finite number {bound}")
    if number < 0 or (number == 0 and not allow_zero):
        raise InvalidParameterError(f"{name}={shown(value)} is out of range: must be {bound}")
    return number


def check_in_range(
    name: str,
    value: Any,
    low: float,
    high: float,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` as a float, or raise if it lies outside the interval.

    Parameters
    ----------
    name : str
        Parameter name, used in the message.
    value : Any
        The value to check.
    low, high : float
        Interval ends; ``math.inf`` is allowed for ``high``.
    low_open, high_open : bool, optional
        Whether each end is excluded.

    Returns
    -------
    float
        The checked value.

    Raises
    ------
    InvalidParameterError
        If ``value`` is not a finite number inside the interval.
    """
    if math.isinf(low) and math.isinf(high):
        return _as_float(name, value, "a finite number")
    interval = f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
    number = _as_float(name, value, f"a finite number in {interval}")
    below = number < low or (low_open and number == low)
    above = number > high or (high_open and number == high)
    if below or above:
        raise InvalidParameterError(
            f"{name}={shown(value)} is out of range: must be in {interval}"
        )
    return number


def check_int(name: str, value: Any, low: int | None = None, high: int | None = None) -> int:
    """Return ``value`` as an int, or raise if it is not an integer in ``[low, high]``.

    Parameters
    ----------
    name : str
        Parameter name, used in the message.
    value : Any
        The value to check (``bool`` is refused).
    low, high : int, optional
        Smallest and largest valid values; None for no limit on that side.

    Returns
    -------
    int
        The checked value.

    Raises
    ------
    InvalidParameterError
        If ``value`` is not an integer inside the interval.
    """
    is_int = isinstance(value, int | np.integer) and not isinstance(value, bool)
    below = low is not None and is_int and value < low
    above = high is not None and is_int and value > high
    if not is_int or below or above:
        limits = [f">= {low}" if low is not None else "", f"<= {high}" if high is not None else ""]
        valid = f"in [{low}, {high}]" if all(limits) else " ".join(filter(None, limits))
        raise InvalidParameterError(
            f"{name}={shown(value)} is out of range: must be an integer {valid}".rstrip()
        )
    return int(value)


def check_choice(name: str, value: Any, choices: tuple[str, ...]) -> str:
    """Return ``value``, or raise if it is not one of ``choices``.

    Parameters
    ----------
    name : str
        Parameter name, used in the message.
    value : Any
        The value to check.
    choices : tuple of str
        The valid words.

    Returns
    -------
    str
        The checked value.

    Raises
    ------
    InvalidParameterError
        If ``value`` is not one of ``choices``.
    """
    if value not in choices:
        listed = ", ".join(repr(c) for c in choices)
        raise InvalidParameterError(f"{name}={shown(value)} is not valid: choose one of {listed}")
    return str(value)


def check_finite_array(name: str, value: Any, shape: tuple[int | None, ...]) -> np.ndarray:
    """Return ``value`` as a float array of the given shape with finite entries.

    Parameters
    ----------
    name : str
        Argument name, used in the message.
    value : array_like
        The array to check.
    shape : tuple of int or None
        Expected shape; ``None`` accepts any length on that axis.

    Returns
    -------
    numpy.ndarray
        A float64 array.

    Raises
    ------
    InvalidShapeError
        On a shape mismatch or a NaN/inf entry.
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidShapeError(f"{name} must be a numeric array, got {shown(value)}") from exc
    expected = "(" + ", ".join("any" if s is None else str(s) for s in shape) + ")"
    if array.ndim != len(shape) or any(
        s is not None and s != actual for s, actual in zip(shape, array.shape, strict=True)
    ):
        raise InvalidShapeError(f"{name} must have shape {expected}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidShapeError(f"{name} must be finite (no NaN or inf), got {shown(value)}")
    return array


def _as_float(name: str, value: Any, expected: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InvalidParameterError(f"{name}={shown(value)} is not a number: must be {expected}")
    number = float(value)
    if not math.isfinite(number):
        raise InvalidParameterError(f"{name}={shown(value)} is out of range: must be {expected}")
    return number

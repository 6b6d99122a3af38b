"""Scenario parameters: one description per field, shared by the CLI, the window and docs.

A scenario's configuration is a frozen dataclass whose defaults are the page's defaults.
Each field is declared with :func:`setting`: its default, the text form it is written in on
the command line (``--set KEY=VALUE``), a one-line help and, for numbers, the interval of valid
values. :func:`check_settings` checks every field against its declaration; a configuration's
``__post_init__`` calls it and adds only the checks that tie fields together, so the CLI, the
interactive sliders and Python share one set of checks and one wording of their errors.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
from collections.abc import Iterable
from typing import Any, Literal, TypeVar

import numpy as np

from .errors import (
    InvalidParameterError,
    UnknownNameError,
    check_choice,
    check_finite_array,
    check_in_range,
    check_int,
    check_positive,
    shown,
)

__all__ = [
    "NON_NEGATIVE",
    "POSITIVE",
    "FieldInfo",
    "Interval",
    "ParamKind",
    "apply_overrides",
    "changed_settings",
    "check_intervals",
    "check_settings",
    "config_to_dict",
    "describe",
    "document_fields",
    "format_value",
    "param",
    "parse_pairs",
    "parse_value",
    "preset_notes",
    "preset_settings",
    "presets_of",
    "schedule_state",
    "setting",
]

ParamKind = Literal[
    "float", "int", "onoff", "schedule", "point", "obstacles", "choice", "float_or_off",
    "points", "gates", "intervals",
]  # fmt: skip
#: A switch over time: ``((t0, on0), (t1, on1), ...)`` with increasing times (s).
Schedule = tuple[tuple[float, bool], ...]
C = TypeVar("C")


@dataclasses.dataclass(frozen=True)
class Interval:
    """The valid values of a numeric setting.

    Attributes
    ----------
    low, high : float
        Ends of the interval (``high`` may be ``math.inf``).
    low_open, high_open : bool
        Whether each end is excluded.
    """

    low: float
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False

    def check(self, name: str, value: Any) -> float:
        """Return ``value`` as a float, or raise :class:`~cbfdocs.errors.InvalidParameterError`.

        Parameters
        ----------
        name : str
            Parameter name, used in the message.
        value : Any
            The value to check.

        Returns
        -------
        float
            The checked value.
        """
        if self.low == 0.0 and self.high == math.inf:  # worded "> 0" or ">= 0"
            return check_positive(name, value, allow_zero=not self.low_open)
        return check_in_range(
            name, value, self.low, self.high, low_open=self.low_open, high_open=self.high_open
        )


#: ``> 0``.
POSITIVE = Interval(0.0, low_open=True)
#: ``>= 0``.
NON_NEGATIVE = Interval(0.0)


def setting(
    default: Any,
    kind: ParamKind,
    help: str,
    *,
    valid: Interval | tuple[int | None, int | None] | None = None,
    choices: tuple[str, ...] = (),
) -> Any:
    """Declare one field of a scenario configuration.

    Parameters
    ----------
    default : Any
        The page's default (immutable).
    kind : str
        Command-line form, as for :func:`param`.
    help : str
        One line shown by ``cbfdocs list``.
    valid : Interval or tuple of int, optional
        Valid values: an :class:`Interval` for ``float`` and ``float_or_off`` fields, a closed
        ``(low, high)`` for ``int`` fields (None: no limit on that side). None: any finite
        number (or any integer).
    choices : tuple of str, optional
        Valid words for ``choice``.

    Returns
    -------
    dataclasses.Field
        The field, for a frozen dataclass.
    """
    return dataclasses.field(default=default, metadata=param(kind, help, choices, valid))


def check_settings(config: Any) -> None:
    """Check every field of a configuration against its :func:`setting` declaration.

    Numbers against their interval (``None`` passes for ``float_or_off``), integers against
    theirs, on/off fields for a bool, words against their choices, points for two finite
    coordinates. Obstacles and gates are checked where they are built (``make_obstacles``,
    ``make_corridor``).

    Parameters
    ----------
    config : dataclass instance
        The configuration.

    Raises
    ------
    InvalidParameterError, InvalidShapeError
        Naming the first field that is not valid, and its valid range.
    """
    for f in dataclasses.fields(config):
        _check_field(f.name, getattr(config, f.name), f.metadata)


def _check_field(name: str, value: Any, meta: Any) -> None:
    kind, valid = meta["kind"], meta.get("valid")
    if kind == "float_or_off" and value is None:
        return
    if kind in ("float", "float_or_off"):
        (valid or Interval(-math.inf)).check(name, value)
    elif kind == "int":
        check_int(name, value, *(valid or (None, None)))
    elif kind == "onoff" and not isinstance(value, bool | np.bool_):
        raise InvalidParameterError(f"{name}={shown(value)} is not valid: must be True or False")
    elif kind == "schedule" and not isinstance(value, bool | np.bool_):
        _check_schedule(name, value)
    elif kind == "choice":
        check_choice(name, value, meta["choices"])
    elif kind == "point":
        check_finite_array(name, value, (2,))
    elif kind == "points" and len(value):
        check_finite_array(name, value, (None, 2))
    elif kind == "intervals":
        check_intervals(name, value)


def param(
    kind: ParamKind,
    help: str,
    choices: tuple[str, ...] = (),
    valid: Interval | tuple[int | None, int | None] | None = None,
) -> dict[str, Any]:
    """Field metadata for a scenario parameter.

    Parameters
    ----------
    kind : str
        How the value is written on the command line: ``float``, ``int``, ``onoff``
        (``on``/``off``), ``schedule`` (``on``, ``off``, or switches over time such as
        ``on@0,off@6``; see :func:`schedule_state`), ``point`` (``x,y``), ``obstacles``
        (``x,y,r;x,y,r``), ``points`` (``x,y;x,y``), ``choice``, ``float_or_off`` (a
        number, or ``off`` for None), ``gates`` (``y,w;y,w``) or ``intervals``
        (``t0,t1;t0,t1``, or ``off`` for none).
    help : str
        One line shown by ``cbfdocs list``.
    choices : tuple of str, optional
        Valid words for ``choice``.
    valid : Interval or tuple of int, optional
        Valid values (see :func:`setting`).

    Returns
    -------
    dict
        Metadata for :func:`dataclasses.field`.
    """
    return {"kind": kind, "help": help, "choices": choices, "valid": valid}


def parse_value(key: str, text: str, meta: dict[str, Any]) -> Any:
    """Parse the text of one ``--set`` value according to its field metadata.

    Parameters
    ----------
    key : str
        Parameter name (for the message).
    text : str
        The text after ``=``.
    meta : dict
        The field's metadata from :func:`param`.

    Returns
    -------
    object
        The parsed value (float, int, bool, tuple, str or None).

    Raises
    ------
    InvalidParameterError
        If the text is not of the field's form.
    """
    kind = meta["kind"]
    try:
        if kind == "float":
            return float(text)
        if kind == "int":
            return int(text)
        if kind == "float_or_off":
            return None if text.strip().lower() in ("off", "none") else float(text)
        if kind == "onoff":
            return _on_off(text)
        if kind == "schedule":
            if "@" not in text:
                return _on_off(text)
            events = []
            for part in text.split(","):
                word, _, when = part.partition("@")
                events.append((float(when), _on_off(word)))
            return tuple(events)
        if kind == "point":
            return _floats(text, 2)
        if kind == "obstacles":
            if not text.strip():
                return ()
            return tuple(_floats(part, 3) for part in text.split(";") if part.strip())
        if kind == "intervals" and text.strip().lower() in ("", "off", "none"):
            return ()
        if kind in ("gates", "points", "intervals"):  # rows of two numbers; empty: none
            return tuple(_floats(part, 2) for part in text.split(";") if part.strip())
        if kind == "choice":
            if text not in meta["choices"]:
                raise ValueError(text)
            return text
    except ValueError:
        raise InvalidParameterError(
            f"{key}={text!r} is not valid: expected {_form(meta)}"
        ) from None
    raise AssertionError(f"unknown parameter kind {kind!r}")


def _on_off(text: str) -> bool:
    word = text.strip().lower()
    if word not in ("on", "off", "true", "false", "1", "0"):
        raise ValueError(text)
    return word in ("on", "true", "1")


def _check_schedule(name: str, value: Any) -> None:
    """A schedule is a non-empty tuple of ``(time >= 0, bool)`` with increasing times."""
    try:
        times = [float(t) for t, _ in value]
        states = [on for _, on in value]
    except (TypeError, ValueError):
        raise InvalidParameterError(
            f"{name}={shown(value)} is not valid: expected on, off or switches like on@0,off@6"
        ) from None
    increasing = all(b > a for a, b in itertools.pairwise(times))
    if not times or times[0] < 0 or not increasing or not all(map(math.isfinite, times)):
        raise InvalidParameterError(
            f"{name}={format_value(value, 'schedule')} is not valid: switch times must be "
            "finite, >= 0 and increasing"
        )
    if not all(isinstance(on, bool | np.bool_) for on in states):
        raise InvalidParameterError(f"{name}={shown(value)} is not valid: states must be on/off")


def schedule_state(value: bool | Schedule, t: float) -> bool:
    """Whether a ``schedule`` setting is on at time ``t``.

    A plain bool is on or off at all times. A schedule ``((t0, s0), (t1, s1), ...)`` is in
    state ``s_k`` from ``t_k`` until the next switch, and in the opposite of ``s0`` before
    ``t0`` (``on@3`` is off until 3 s). Times are compared with a tolerance of ``1e-9`` s, so
    a switch at a multiple of the step takes effect at that step.

    Parameters
    ----------
    value : bool or tuple of (float, bool)
        The setting's value.
    t : float
        Time (s).

    Returns
    -------
    bool
        The state.
    """
    if isinstance(value, bool | np.bool_):
        return bool(value)
    state = not value[0][1]
    for when, on in value:
        if t >= when - 1e-9:
            state = bool(on)
    return state


def apply_overrides(config: C, pairs: Iterable[str]) -> C:
    """Return a copy of ``config`` with ``KEY=VALUE`` overrides applied (and re-validated).

    Parameters
    ----------
    config : dataclass instance
        A scenario configuration.
    pairs : iterable of str
        ``KEY=VALUE`` texts, applied in order.

    Returns
    -------
    dataclass instance
        The new configuration.

    Raises
    ------
    UnknownNameError
        On a key that is not a parameter.
    InvalidParameterError
        On a malformed pair or an out-of-range value.
    """
    changes = parse_pairs(type(config), pairs)
    changes = {**preset_settings(type(config), changes), **changes}
    return dataclasses.replace(config, **changes)  # type: ignore[type-var]


def parse_pairs(config_cls: type, pairs: Iterable[str]) -> dict[str, Any]:
    """The field values that ``KEY=VALUE`` texts give, checked against the fields.

    Parameters
    ----------
    config_cls : type
        A configuration dataclass.
    pairs : iterable of str
        ``KEY=VALUE`` texts; a later one wins.

    Returns
    -------
    dict
        Field name -> parsed value.

    Raises
    ------
    UnknownNameError
        On a key that is not a parameter.
    InvalidParameterError
        On a malformed pair or an out-of-range value.
    """
    fields = {f.name: f for f in dataclasses.fields(config_cls)}
    changes: dict[str, Any] = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        key = key.strip()
        if not sep:
            raise InvalidParameterError(f"--set {pair!r} is not of the form KEY=VALUE")
        if key not in fields:
            raise UnknownNameError(
                f"unknown parameter {key!r}: choose one of {', '.join(sorted(fields))}"
            )
        changes[key] = parse_value(key, text, dict(fields[key].metadata))
    return changes


def presets_of(config_cls: type) -> dict[tuple[str, Any], dict[str, Any]]:
    """The presets a configuration class declares in its ``PRESETS`` class attribute.

    A preset is a choice that brings its own settings: ``{("scenario", "ong2025"): {"n": 5,
    ...}}`` says that ``--set scenario=ong2025`` also sets ``n=5`` and the rest, unless the
    same command line sets them itself.

    Parameters
    ----------
    config_cls : type
        A configuration dataclass.

    Returns
    -------
    dict
        ``(field, value) -> settings``; empty when the class declares none.
    """
    return dict(vars(config_cls).get("PRESETS", {}))


def preset_settings(config_cls: type, changes: dict[str, Any]) -> dict[str, Any]:
    """The settings the presets among ``changes`` bring, for the fields ``changes`` leaves.

    Parameters
    ----------
    config_cls : type
        A configuration dataclass.
    changes : dict
        Field values given on the command line.

    Returns
    -------
    dict
        Field values of the chosen presets, less those ``changes`` sets itself.
    """
    out: dict[str, Any] = {}
    for (key, value), settings in presets_of(config_cls).items():
        if changes.get(key, dataclasses.MISSING) == value:
            out.update({k: v for k, v in settings.items() if k not in changes})
    return out


def preset_notes(config_cls: type, pairs: Iterable[str]) -> list[str]:
    """One sentence per preset setting that an explicit ``--set`` overrides.

    Parameters
    ----------
    config_cls : type
        A configuration dataclass.
    pairs : iterable of str
        The ``KEY=VALUE`` texts of the command line.

    Returns
    -------
    list of str
        For example ``"n=6 overrides the ong2025 preset's n=5"``.
    """
    fields = {f.name: f for f in dataclasses.fields(config_cls)}
    given = parse_pairs(config_cls, pairs)
    notes = []
    for (key, value), settings in presets_of(config_cls).items():
        if given.get(key, dataclasses.MISSING) != value:
            continue
        for name, preset in settings.items():
            if name in given and given[name] != preset:
                kind = fields[name].metadata["kind"]
                notes.append(
                    f"{name}={format_value(given[name], kind)} overrides the {value} preset's "
                    f"{name}={format_value(preset, kind)}"
                )
    return notes


def config_to_dict(config: Any) -> dict[str, Any]:
    """JSON-ready dictionary of a configuration (tuples become lists).

    Parameters
    ----------
    config : dataclass instance
        A scenario configuration.

    Returns
    -------
    dict
        Field name to plain value.
    """

    def plain(value: Any) -> Any:
        if isinstance(value, tuple | list):
            return [plain(v) for v in value]
        return value

    return {f.name: plain(getattr(config, f.name)) for f in dataclasses.fields(config)}


def changed_settings(config: Any) -> list[str]:
    """The ``KEY=VALUE`` texts that turn the default configuration into ``config``.

    Each text parses back (:func:`apply_overrides`) to the same value, so a message can tell
    the user the exact ``--set`` options of a run.

    Parameters
    ----------
    config : dataclass instance
        A scenario configuration.

    Returns
    -------
    list of str
        One ``KEY=VALUE`` per field that differs from its default, in field order; a field
        a chosen preset sets (:func:`presets_of`) counts as default at the preset's value.
    """
    implied: dict[str, Any] = {}
    for (key, choice), settings in presets_of(type(config)).items():
        if getattr(config, key) == choice:
            implied.update(settings)
    out = []
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        default = implied.get(f.name, f.default)
        if default is not dataclasses.MISSING and value == default:
            continue
        out.append(f"{f.name}={format_value(value, f.metadata['kind'])}")
    return out


def format_value(value: Any, kind: ParamKind) -> str:
    """The command-line text of a setting's value (the inverse of :func:`parse_value`).

    Parameters
    ----------
    value : Any
        The value.
    kind : str
        The setting's kind (see :func:`setting`).

    Returns
    -------
    str
        For example ``"0.5"``, ``"off"``, ``"-4.5,0"``, ``"1,2,0.5;3,0,0.4"`` or
        ``"0,0.7;1.7,0.9"``.
    """
    if kind in ("onoff", "schedule") and isinstance(value, bool | np.bool_):
        return "on" if value else "off"
    if kind == "schedule":
        return ",".join(f"{'on' if on else 'off'}@{_number(t)}" for t, on in value)
    if value is None:
        return "off"
    if kind == "point":
        return ",".join(_number(v) for v in value)
    if kind == "intervals" and not value:
        return "off"
    if kind in ("obstacles", "points", "gates", "intervals"):
        return ";".join(",".join(_number(v) for v in row) for row in value)
    if kind in ("float", "float_or_off"):
        return _number(value)
    return str(value)


def _number(value: Any) -> str:
    """A float as the shortest text that reads back to it (``2`` rather than ``2.0``)."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


@dataclasses.dataclass(frozen=True)
class FieldInfo:
    """What ``cbfdocs list DEMO`` shows of one setting.

    Attributes
    ----------
    key : str
        Field name (the ``--set`` key).
    form : str
        How the value is written, e.g. ``"a number"`` or ``"'x,y'"``.
    default : str
        The default, written as on the command line.
    unit : str
        The unit, from the help text's closing parentheses (``""`` when dimensionless).
    help : str
        The one-line help.
    """

    key: str
    form: str
    default: str
    unit: str
    help: str


def describe(config_cls: type) -> list[FieldInfo]:
    """One :class:`FieldInfo` per parameter of a configuration class, in field order.

    Parameters
    ----------
    config_cls : type
        A configuration dataclass.

    Returns
    -------
    list of FieldInfo
        One row per field.
    """
    rows = []
    for f in dataclasses.fields(config_cls):
        meta = dict(f.metadata)
        text = meta.get("help", "")
        default = "" if f.default is dataclasses.MISSING else format_value(f.default, meta["kind"])
        rows.append(FieldInfo(f.name, _form(meta), default, _unit(text), text))
    return rows


def _unit(text: str) -> str:
    """The unit of a help text, by this project's convention: ``"... > 0 (m/s)"``.

    The first parenthesised word after a space counts (``"(1/s)"``, ``"(m)"``, also
    before a further condition: ``"beta0 >= 0 (1/s), beta0 dt < 1"``), not a remark such
    as ``"(hard QP)"``, a quoted word (``"('clipping')"``) or a number.
    """
    for match in _UNIT.finditer(text):
        inside = match.group(1)
        if not inside.startswith("'") and not inside.isdigit():
            return inside
    return ""


#: A unit in a help text: a parenthesised word after a space, e.g. " (m/s)".
_UNIT = re.compile(r" \(([^()\s,]+)\)")


def document_fields(cls: type[C]) -> type[C]:
    """Class decorator: append a numpydoc ``Parameters`` section built from field metadata.

    The help text of each field is written once (in :func:`param`) and shows up in the API
    reference, in ``cbfdocs list DEMO`` and in error messages alike.

    Parameters
    ----------
    cls : type
        A dataclass whose fields carry :func:`param` metadata.

    Returns
    -------
    type
        The same class, with its docstring extended.
    """
    lines = ["", "    Parameters", "    ----------"]
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        default = f.default if f.default is not dataclasses.MISSING else None
        kind = f.metadata["kind"]
        lines.append(f"    {f.name} : {_PYTHON_TYPES[kind]}, default {default!r}")
        lines.append(
            f"        {f.metadata.get('help', '')}; on the command line {_form(dict(f.metadata))}."
        )
    cls.__doc__ = (cls.__doc__ or "").rstrip() + "\n" + "\n".join(lines) + "\n"
    return cls


_PYTHON_TYPES = {
    "float": "float",
    "int": "int",
    "float_or_off": "float or None",
    "onoff": "bool",
    "schedule": "bool or tuple of (float, bool)",
    "point": "tuple of float",
    "obstacles": "tuple of tuple of float",
    "choice": "str",
    "points": "tuple of tuple of float",
    "gates": "tuple of tuple of float",
    "intervals": "tuple of tuple of float",
}


def _floats(text: str, count: int) -> tuple[float, ...]:
    parts = [p for p in text.split(",")]
    if len(parts) != count:
        raise ValueError(text)
    return tuple(float(p) for p in parts)


def _form(meta: dict[str, Any]) -> str:
    return {
        "float": "a number",
        "int": "an integer",
        "float_or_off": "a number or 'off'",
        "onoff": "'on' or 'off'",
        "schedule": "'on', 'off' or switches like 'on@0,off@6'",
        "point": "'x,y'",
        "obstacles": "'x,y,r;x,y,r;...'",
        "points": "'x,y;x,y;...' (empty: the scenario's own)",
        "choice": "one of " + ", ".join(repr(c) for c in meta.get("choices", ())),
        "gates": "'y,w;y,w;...'",
        "intervals": "'t0,t1;t0,t1;...' or 'off'",
    }[meta["kind"]]


def check_intervals(name: str, value: Any) -> tuple[tuple[float, float], ...]:
    """Check time intervals ``((t0, t1), ...)``: ``0 <= t0 < t1``, sorted, not overlapping.

    Parameters
    ----------
    name : str
        Parameter name, used in the message.
    value : Any
        The intervals.

    Returns
    -------
    tuple of tuple of float
        The intervals as floats.

    Raises
    ------
    InvalidParameterError
        On an interval that is empty, starts before 0, or overlaps (or precedes) the one
        before it.
    """
    if len(value) == 0:
        return ()
    rows = check_finite_array(name, value, (None, 2))
    for i, (t0, t1) in enumerate(rows):
        if not 0.0 <= t0 < t1:
            raise InvalidParameterError(
                f"{name}: interval {i} ({t0:g}, {t1:g}) is not valid: must have 0 <= start < end"
            )
        if i and t0 < rows[i - 1, 1]:
            raise InvalidParameterError(
                f"{name}: interval {i} ({t0:g}, {t1:g}) overlaps or precedes interval {i - 1} "
                f"({rows[i - 1, 0]:g}, {rows[i - 1, 1]:g}): give them in order, not overlapping"
            )
    return tuple((float(a), float(b)) for a, b in rows)

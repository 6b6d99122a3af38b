"""Metrics as a reader reads them: the tables the gallery pages print.

A metric dictionary holds exact floats (``0.05081128727062034``, ``10.95000000000002``);
a page shows them rounded to what the run can tell, with booleans as words and missing
values as a dash. The JSON of ``cbfdocs run --json`` keeps the exact numbers.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

__all__ = ["format_value", "metrics_table"]


def format_value(value: Any, digits: int = 4) -> str:
    """One metric value as text: floats to ``digits`` significant digits.

    Parameters
    ----------
    value : object
        A number, a boolean, None, a string or a sequence of those.
    digits : int, optional
        Significant digits of a float.

    Returns
    -------
    str
        ``0.05081``, ``10.95``, ``yes``/``no``, ``—`` for None.
    """
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "∞" if value > 0 else "−∞"
        if value == 0:
            return "0"
        return f"{value:.{digits}g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(format_value(v, digits) for v in value) + "]"
    try:  # numpy scalars
        return format_value(value.item(), digits)
    except AttributeError:
        return str(value)


def metrics_table(metrics: Mapping[str, Any], keys: Iterable[str], digits: int = 4) -> str:
    """Rows ``name  value``, names aligned, values rounded by :func:`format_value`.

    Parameters
    ----------
    metrics : dict
        A scenario's metrics.
    keys : iterable of str
        The metrics to show, in order.
    digits : int, optional
        Significant digits of floats.

    Returns
    -------
    str
        One line per key.
    """
    keys = list(keys)
    width = max((len(k) for k in keys), default=0)
    return "\n".join(f"{k:{width}s}  {format_value(metrics[k], digits)}" for k in keys)

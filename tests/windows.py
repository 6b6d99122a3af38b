"""The interactive window in tests: open one on a demo, and press the mouse on it."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import matplotlib.pyplot as plt
from matplotlib.backend_bases import MouseEvent

from cbfdocs.interactive import PlayWindow
from cbfdocs.scenarios import DemoSpec, get_demo


@contextmanager
def open_window(
    spec: DemoSpec | str, config: Any = None, dpi: float | None = 60
) -> Iterator[PlayWindow]:
    """A window on ``spec`` (a demo or its name) at the window's default size, closed after.

    ``config`` defaults to the demo's default configuration; ``dpi=None`` is matplotlib's.
    """
    if isinstance(spec, str):
        spec = get_demo(spec)
    fig = plt.figure(figsize=(11, 6.5), dpi=dpi)
    try:
        yield PlayWindow(spec, spec.make(spec.config_cls() if config is None else config), fig)
    finally:
        plt.close(fig)


def mouse(win: PlayWindow, name: str, x: float, y: float) -> None:
    """Send the mouse event ``name`` (left button) at the data point ``(x, y)``."""
    px, py = win.ax.transData.transform((x, y))
    win.fig.canvas.callbacks.process(name, MouseEvent(name, win.fig.canvas, px, py, button=1))

"""Gallery thumbnails chosen on purpose: the scene of a demo's video at its telling moment.

sphinx-gallery makes a thumbnail of a whole figure, shrunk: a time series, a legend that
cannot be read, or a corner of a video frame. :func:`save_thumbnail` draws one row of a
demo's animation, crops the frame to its scene, and writes it where the gallery script's
``sphinx_gallery_thumbnail_path`` points (``auto_examples/images/cbfdocs_thumb_NAME.png``);
by default the row is the one where the filter changes the input most, the moment the
demo is about.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..sim import Trajectory
from .explorer import explorer_dir

__all__ = ["THUMBNAIL_PATTERN", "save_thumbnail", "telling_row"]

#: File name of a demo's thumbnail, in the gallery's images folder.
THUMBNAIL_PATTERN = "cbfdocs_thumb_{name}.png"


def telling_row(traj: Trajectory) -> int:
    """The row where the filter changes the input most (the middle row if it never does).

    Parameters
    ----------
    traj : Trajectory
        A recorded run.

    Returns
    -------
    int
        A row index.
    """
    try:
        values = np.asarray(traj.modification, dtype=float)[:-1]
    except (AttributeError, ValueError):
        values = np.zeros(0)
    values = np.nan_to_num(values, nan=0.0)
    if values.size == 0 or not np.any(values > 1e-9):
        return len(traj) // 2
    return int(np.argmax(values))


def save_thumbnail(
    anim: Any, name: str, row: int, directory: str | Path | None = None
) -> Path | None:
    """Write the scene of one row of an animation as the gallery thumbnail ``name``.

    Parameters
    ----------
    anim : matplotlib.animation.FuncAnimation
        An animation made by :func:`cbfdocs.viz.animate` (its frames are trajectory rows).
    name : str
        The demo's file stem, e.g. ``"herding"``.
    row : int
        The trajectory row to show (see :func:`telling_row`).
    directory : str or path-like, optional
        Where to write (default: the gallery's images folder during a site build).

    Returns
    -------
    pathlib.Path or None
        The image, or None outside a site build without ``directory``.
    """
    if directory is None:
        published = explorer_dir()
        if published is None:
            return None
        directory = published.parent / "images"
    folder = Path(directory)
    folder.mkdir(parents=True, exist_ok=True)
    fig = anim._fig
    anim._func(int(row))
    fig.canvas.draw()
    pixels = np.asarray(fig.canvas.buffer_rgba()).copy()
    box = fig.axes[0].get_tightbbox(fig.canvas.get_renderer()).padded(4)
    height = pixels.shape[0]
    x0, x1 = max(int(box.x0), 0), min(int(np.ceil(box.x1)), pixels.shape[1])
    y0, y1 = max(int(height - box.y1), 0), min(int(np.ceil(height - box.y0)), height)
    target = folder / THUMBNAIL_PATTERN.format(name=name)
    import matplotlib.image

    matplotlib.image.imsave(target, pixels[y0:y1, x0:x1])
    return target

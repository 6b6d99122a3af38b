"""mp4 animations of recorded runs, drawn by the one scene renderer."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from matplotlib.animation import FFMpegWriter, FuncAnimation, writers
from matplotlib.artist import Artist
from matplotlib.axes import Axes

from ..sim import Trajectory
from .scene import Scene, SceneRenderer, scene_from_trajectory

__all__ = [
    "VIDEO_WRITER",
    "CanvasFFMpegWriter",
    "RowOverlay",
    "animate",
    "frame_indices",
    "playback_speed",
    "view_limits",
]

#: Name of :class:`CanvasFFMpegWriter` for ``Animation.save(..., writer=VIDEO_WRITER)``.
VIDEO_WRITER = "cbfdocs-ffmpeg"

#: Draws extra artists for row ``k`` of a run on the animation's axes; returns them.
RowOverlay = Callable[[int], list[Any]]


def frame_indices(n_rows: int, max_frames: int) -> np.ndarray:
    """At most ``max_frames`` evenly spaced rows, always including the first and last.

    Parameters
    ----------
    n_rows : int
        Rows of the trajectory.
    max_frames : int
        Frame budget.

    Returns
    -------
    numpy.ndarray
        Row indices.
    """
    if n_rows <= max_frames:
        return np.arange(n_rows)
    return np.unique(np.linspace(0, n_rows - 1, max_frames).round().astype(int))


def view_limits(traj: Trajectory, pad: float = 0.6) -> tuple[tuple[float, float], ...]:
    """View limits containing the path, the goals and the obstacles' safe discs.

    Parameters
    ----------
    traj : Trajectory
        A recorded run.
    pad : float, optional
        Margin around everything (m).

    Returns
    -------
    tuple
        ``((x_min, x_max), (y_min, y_max))``.
    """
    obs = traj.obstacles.reshape(-1, 4)
    obs = obs[~np.isnan(obs[:, 0])]
    if traj.agent_status is not None:  # N agents: every position, goal and region
        return _group_view_limits(traj, obs, pad)
    xs = np.concatenate(
        [traj.x[:, 0], traj.goal[:, 0], obs[:, 0] - obs[:, 3], obs[:, 0] + obs[:, 3]]
    )
    ys = np.concatenate(
        [traj.x[:, 1], traj.goal[:, 1], obs[:, 1] - obs[:, 3], obs[:, 1] + obs[:, 3]]
    )
    return (xs.min() - pad, xs.max() + pad), (ys.min() - pad, ys.max() + pad)


def _group_view_limits(
    traj: Trajectory, obs: np.ndarray, pad: float
) -> tuple[tuple[float, float], ...]:
    points = [traj.x.reshape(-1, 2), traj.goal.reshape(-1, 2)]
    points += [obs[:, :2] - obs[:, 3:4], obs[:, :2] + obs[:, 3:4]]
    if "regions" in traj.extras:
        corners = traj.extras["regions"].reshape(-1, 4)
        points += [corners[:, :2], corners[:, 2:]]
    every = np.concatenate(points)
    margin = pad + (
        float(traj.extras["agent_radius"].max()) if "agent_radius" in traj.extras else 0
    )
    low, high = every.min(axis=0) - margin, every.max(axis=0) + margin
    return (float(low[0]), float(high[0])), (float(low[1]), float(high[1]))


def animate(
    traj: Trajectory,
    *,
    max_frames: int = 100,
    fps: int = 16,
    figsize: tuple[float, float] = (8.0, 5.0),
    dpi: int = 120,
    title: str = "",
    overlay: Callable[[Axes, tuple[float, float], tuple[float, float]], RowOverlay] | None = None,
    goal_tol: float = 0.05,
    view: tuple[tuple[float, float], tuple[float, float]] | None = None,
    scene: Callable[[Trajectory, int], Scene] | None = None,
    renderer_options: dict[str, Any] | None = None,
) -> FuncAnimation:
    """Animate a run: one frame per selected row, drawn by :class:`SceneRenderer`.

    The scene fills the frame; a clock in its corner gives the time, and a strip under it
    shows the safety status over the whole run, with a cursor at the current time and the
    four status colours named. Rows after the robot has reached its goal (or stopped
    moving for good) are left out, but for half a second (:func:`~.explorer.active_rows`).

    Parameters
    ----------
    traj : Trajectory
        A recorded run.
    max_frames : int, optional
        Frame budget (rows are subsampled evenly).
    fps : int, optional
        Frames per second of the video.
    figsize : tuple of float, optional
        Figure size (inches).
    dpi : int, optional
        Figure resolution; with ``figsize`` this sets the video size (960 x 600 pixels by
        default).
    title : str, optional
        Axes title.
    overlay : callable, optional
        ``overlay(ax, xlim, ylim)`` builds a demo's extra drawing (e.g. the disturbance field
        of demo 3) and returns a function that updates it for row ``k``.
    goal_tol : float, optional
        Distance that counts as reaching the goal (m), for trimming the idle tail.
    view : tuple, optional
        ``((x_min, x_max), (y_min, y_max))`` (default :func:`view_limits`).
    scene : callable, optional
        ``scene(traj, k)``: the :class:`~cbfdocs.viz.Scene` of row ``k`` (default
        :func:`~cbfdocs.viz.scene_from_trajectory`), for a run whose state is not a
        position (the cruise control's speed and gap, drawn as a road).
    renderer_options : dict, optional
        Further :class:`SceneRenderer` keyword arguments (e.g. ``robot_radius``).

    Returns
    -------
    matplotlib.animation.FuncAnimation
        Save it with ``anim.save("run.mp4")`` or let sphinx-gallery embed it.
    """
    import matplotlib.pyplot as plt

    from .explorer import active_rows

    fig = plt.figure(figsize=figsize, dpi=dpi, facecolor="white")
    ax = fig.add_axes((0.085, 0.27, 0.905, 0.66 if title else 0.71))
    strip = fig.add_axes((0.085, 0.135, 0.905, 0.04))
    xlim, ylim = view or view_limits(traj, pad=0.3)
    agents = traj.agent_status is not None
    options: dict[str, Any] = {"legend": False, **(renderer_options or {})}
    renderer = SceneRenderer(
        ax,
        xlim,
        ylim,
        velocity=not agents and traj.x.shape[1] >= 4 and scene is None,
        agents=agents,
        **options,
    )
    scene_at = scene_from_trajectory if scene is None else scene
    if title:
        ax.set_title(title, fontsize=11)
    rows = active_rows(traj, goal_tol)
    frames = frame_indices(rows, max_frames)
    cursor = _status_strip(strip, traj, rows)
    clock = ax.text(
        0.01,
        0.98,
        "",
        transform=ax.transAxes,
        va="top",
        fontsize=12,
        family="monospace",
        bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none"},
        zorder=10,
    )
    draw_extra = overlay(ax, xlim, ylim) if overlay is not None else None
    speed = playback_speed(traj.t, frames, fps)

    def draw(k: int) -> list:
        changed = renderer.update(scene_at(traj, int(k)))
        clock.set_text(f"t = {traj.t[int(k)]:5.2f} s\n{speed:.2g}× speed")
        cursor.set_xdata([traj.t[int(k)]] * 2)
        changed += [clock, cursor]
        return changed + (draw_extra(int(k)) if draw_extra is not None else [])

    draw(int(frames[0]))
    moving = [*renderer.artists, clock, cursor]
    if draw_extra is not None:
        moving += draw_extra(int(frames[0]))
    _freeze_background(fig, moving)
    return FuncAnimation(fig, draw, frames=frames, interval=1000 / fps, blit=False, repeat=True)


def playback_speed(t: Any, frames: Any, fps: int) -> float:
    """Simulated seconds per second of video: the speed the clock names.

    Parameters
    ----------
    t : array_like
        Times of the trajectory's rows (s).
    frames : array_like of int
        The rows shown, one per video frame.
    fps : int
        Frames per second of the video.

    Returns
    -------
    float
        For example 4.0: the video plays four times faster than the run.
    """
    import numpy as np

    rows = np.asarray(frames, dtype=int)
    if rows.size < 2:
        return 1.0
    times = np.asarray(t, dtype=float)
    return float((times[rows[-1]] - times[rows[0]]) * fps / (rows.size - 1))


def _freeze_background(fig: Any, moving: list[Any]) -> None:
    """Draw everything that does not move once, as one image behind the moving artists.

    Axes, ticks, labels, legends and the status strip are the same in every frame, and they
    are most of the drawing time; the video is saved at the figure's own resolution, so the
    image lines up with them pixel for pixel.
    """
    import numpy as np

    shown = [a for a in moving if a.get_visible()]
    for artist in shown:
        artist.set_visible(False)
    fig.canvas.draw()
    background = np.asarray(fig.canvas.buffer_rgba()).copy()
    for artist in shown:
        artist.set_visible(True)
    keep = {id(a) for a in moving}
    for ax in fig.axes:
        for child in ax.get_children():
            if id(child) not in keep:
                child.set_visible(False)
    fig.patch.set_visible(False)
    fig.add_artist(_Backdrop(background))


class _Backdrop(Artist):
    """A canvas-sized RGBA image copied to the canvas as it is, without resampling.

    ``figimage`` would do the same through matplotlib's image resampler, which costs more
    than all the moving artists of a frame together.
    """

    def __init__(self, rgba: np.ndarray) -> None:
        super().__init__()
        self._rows_bottom_up = np.ascontiguousarray(rgba[::-1])  # Agg's draw_image order
        self.set_zorder(-10)

    def draw(self, renderer: Any) -> None:
        """Copy the image to the canvas's lower left corner."""
        if not self.get_visible():
            return
        gc = renderer.new_gc()
        renderer.draw_image(gc, 0, 0, self._rows_bottom_up)
        gc.restore()
        self.stale = False


@writers.register(VIDEO_WRITER)
class CanvasFFMpegWriter(FFMpegWriter):
    """ffmpeg writer that sends each frame as the animation has just drawn it.

    matplotlib's writers call ``savefig`` for every frame, which draws the whole figure a
    second time after the animation's own draw of that frame. This writer sends the drawn
    canvas instead, and draws only when nothing has drawn the figure since the last frame
    (or when the frame is asked for at another resolution than the figure's). The frames
    are the same pixels as ``FFMpegWriter``'s.

    Parameters
    ----------
    fps : int, default: 5
        Frames per second of the video.
    codec : str, optional
        ffmpeg codec (matplotlib's ``animation.codec`` by default).
    bitrate : int, optional
        Bitrate in kbit/s (ffmpeg's choice by default).
    extra_args : list of str, optional
        Further ffmpeg arguments.
    metadata : dict, optional
        Metadata of the video file (title, artist, ...).

    Examples
    --------
    >>> from matplotlib.animation import writers
    >>> from cbfdocs.viz import configure_ffmpeg
    >>> ffmpeg = configure_ffmpeg()  # the writer is available once ffmpeg is found
    >>> writers[VIDEO_WRITER] is CanvasFFMpegWriter
    True
    """

    def setup(self, fig: Any, outfile: Any, dpi: float | None = None) -> None:
        """Start ffmpeg, reading raw RGBA frames of the figure's canvas.

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            The animated figure.
        outfile : str or path-like
            The video file.
        dpi : float, optional
            Resolution of the frames (the figure's by default).
        """
        self.frame_format = "rgba"
        super().setup(fig, outfile, dpi)
        self._drawn = False
        self._watch = fig.canvas.mpl_connect("draw_event", self._note_draw)

    def _note_draw(self, event: Any) -> None:
        self._drawn = True

    def grab_frame(self, **savefig_kwargs: Any) -> None:
        """Send the current frame to ffmpeg.

        Parameters
        ----------
        **savefig_kwargs
            ``savefig`` options. ``Animation.save`` passes a background colour to blend
            transparent pixels onto; an opaque canvas has none, so it is sent as drawn.
            Any other option, a transparent pixel or another resolution than the figure's
            leaves the frame to ``savefig``, as in ``FFMpegWriter``.
        """
        canvas: Any = self.fig.canvas  # an Agg canvas: it has buffer_rgba
        blend_only = set(savefig_kwargs) <= {"facecolor", "transparent"}
        if not blend_only or savefig_kwargs.get("transparent") or self.dpi != self.fig.dpi:
            super().grab_frame(**savefig_kwargs)
            return
        if not self._drawn:
            canvas.draw()
        frame = np.asarray(canvas.buffer_rgba())
        if frame.shape[1::-1] != tuple(self.frame_size) or not np.all(frame[..., 3] == 255):
            super().grab_frame(**savefig_kwargs)
            return
        process: Any = self._proc  # type: ignore[attr-defined]  # MovieWriter's ffmpeg
        process.stdin.write(frame.tobytes())
        self._drawn = False

    def finish(self) -> None:
        """Stop watching the figure's draws and close the video."""
        self.fig.canvas.mpl_disconnect(self._watch)
        super().finish()


def _status_strip(ax: Axes, traj: Trajectory, rows: int) -> Any:
    """The safety status of rows ``[0, rows)`` as a colour strip; returns its time cursor."""
    from matplotlib.colors import to_rgb
    from matplotlib.patches import Patch

    from ..status import SafetyStatus

    t = traj.t[:rows]
    colors = np.array([to_rgb(SafetyStatus(int(s)).color) for s in np.asarray(traj.status)[:rows]])
    # one image, not one bar per row: the strip is redrawn with every frame of the video
    ax.imshow(
        colors[None],
        aspect="auto",
        interpolation="nearest",
        extent=(float(t[0]), float(t[-1]) + traj.dt, 0.0, 1.0),
    )
    ax.set_xlim(float(t[0]), float(t[-1]) + traj.dt)
    ax.set_ylim(0, 1)
    ax.set_yticks([])
    ax.tick_params(axis="x", labelsize=9)
    ax.set_xlabel("time (s)", fontsize=9, labelpad=1)
    ax.set_ylabel("status", fontsize=9, rotation=0, ha="right", va="center")
    ax.legend(
        handles=[Patch(color=s.color, label=s.label) for s in SafetyStatus],
        loc="upper center",
        bbox_to_anchor=(0.5, -1.9),
        ncol=4,
        fontsize=9,
        frameon=False,
        handlelength=1.2,
        columnspacing=1.2,
    )
    (cursor,) = ax.plot([t[0], t[0]], [0, 1], color="black", lw=2)
    return cursor

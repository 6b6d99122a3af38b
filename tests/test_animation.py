"""The mp4 pipeline: the frozen background and the writer that sends drawn canvases."""

from __future__ import annotations

import hashlib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from cbfdocs.scenarios.point_robot import PointRobot, PointRobotConfig
from cbfdocs.sim import simulate
from cbfdocs.viz import animate, configure_ffmpeg
from cbfdocs.viz.animation import VIDEO_WRITER, _freeze_background


@pytest.fixture(scope="module")
def run():
    configure_ffmpeg()
    robot = PointRobot(PointRobotConfig())
    return simulate(robot, steps=240, until=robot.at_goal)


def canvas_pixels(fig) -> np.ndarray:
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba()).copy()


def test_a_frozen_background_draws_the_same_pixels() -> None:
    fig, ax = plt.subplots(figsize=(4.0, 3.0), dpi=100)
    ax.plot([0, 1], [0, 1], label="still")
    (moving,) = ax.plot([0.2], [0.7], "o", color="tab:red")
    ax.legend(loc="lower right")
    ax.set_title("a title")
    before = canvas_pixels(fig)
    _freeze_background(fig, [moving])
    assert not any(line.get_visible() for line in ax.lines if line is not moving)
    assert np.array_equal(canvas_pixels(fig), before)
    moving.set_data([0.8], [0.3])  # the moving artist still moves over the frozen image
    assert not np.array_equal(canvas_pixels(fig), before)
    plt.close(fig)


def save(run, path: Path, writer: str) -> int:
    """Save the run's animation with ``writer``; returns the number of figure draws."""
    anim = animate(run, max_frames=24)
    draws = []
    anim._fig.canvas.mpl_connect("draw_event", lambda event: draws.append(1))
    anim.save(path, writer=writer)
    plt.close(anim._fig)
    return len(draws)


def digest(path: Path) -> str:
    return hashlib.md5(path.read_bytes()).hexdigest()


def test_canvas_writer_sends_the_same_frames_drawing_each_once(run, tmp_path: Path) -> None:
    plain = tmp_path / "plain.mp4"
    ours = tmp_path / "ours.mp4"
    plain_draws = save(run, plain, "ffmpeg")
    our_draws = save(run, ours, VIDEO_WRITER)
    assert digest(ours) == digest(plain)  # same encoder input: same bytes
    assert our_draws <= 24 + 2 < plain_draws  # matplotlib's writer draws every frame twice


def test_canvas_writer_falls_back_to_savefig_at_another_resolution(run, tmp_path) -> None:
    anim = animate(run, max_frames=8)
    path = tmp_path / "small.mp4"
    anim.save(path, writer=VIDEO_WRITER, dpi=anim._fig.dpi / 2)
    plt.close(anim._fig)
    assert path.stat().st_size > 0


def test_side_legend_stays_inside_the_frame():
    """A legend beside a scene that fills the frame's width is not cut off (issue 23)."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    from cbfdocs.viz.style import side_legend

    fig = plt.figure(figsize=(8.0, 5.0), dpi=120)
    ax = fig.add_axes((0.085, 0.27, 0.905, 0.66))
    handles = [Line2D([], [], color="C0"), Line2D([], [], color="C1")]
    legend = side_legend(ax, handles, ["true drift f(x)", "learned Φ(x, θ̂) (a long label)"])
    fig.canvas.draw()
    box = legend.get_window_extent()
    assert box.x1 <= fig.bbox.x1 and box.x0 >= ax.get_window_extent().x1
    plt.close(fig)


def test_playback_speed_is_simulated_seconds_per_video_second():
    import numpy as np

    from cbfdocs.viz.animation import playback_speed

    t = np.arange(0, 10.01, 0.01)  # 10 s in 1001 rows
    frames = np.linspace(0, 1000, 41).round().astype(int)  # 41 frames: 2.5 s at 16 fps
    assert playback_speed(t, frames, 16) == pytest.approx(4.0)
    assert playback_speed(t, frames[:1], 16) == 1.0

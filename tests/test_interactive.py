"""`cbfdocs play` driven headlessly with synthesised matplotlib events."""

from __future__ import annotations

import dataclasses

import matplotlib.pyplot as plt
import numpy as np
import pytest
from windows import mouse, open_window

from cbfdocs.scenarios import get_demo
from cbfdocs.status import SafetyStatus


@pytest.fixture
def window():
    with open_window("point-robot") as win:
        yield win


def test_click_on_empty_space_moves_the_goal(window):
    mouse(window, "button_press_event", 3.0, -2.0)
    np.testing.assert_allclose(window.scenario.goal, [3.0, -2.0], atol=1e-6)


def test_drag_moves_an_obstacle(window):
    before = window.scenario.obstacles.centers[0].copy()
    goal = window.scenario.goal.copy()
    mouse(window, "button_press_event", *before)
    mouse(window, "motion_notify_event", -1.0, 1.8)
    mouse(window, "button_release_event", -1.0, 1.8)
    np.testing.assert_allclose(window.scenario.obstacles.centers[0], [-1.0, 1.8], atol=1e-6)
    np.testing.assert_array_equal(window.scenario.goal, goal)  # a drag is not a goal click
    mouse(window, "motion_notify_event", 0.0, 0.0)  # released: no longer dragging
    np.testing.assert_allclose(window.scenario.obstacles.centers[0], [-1.0, 1.8], atol=1e-6)


def test_sliders_change_the_running_scenario(window):
    window.advance(5)
    window.sliders["alpha"].set_val(5.0)
    assert window.scenario.config.alpha == 5.0
    window.sliders["rho"].set_val(0.0)
    assert window.scenario.config.rho is None
    window.sliders["rho"].set_val(200.0)
    assert window.scenario.config.rho == pytest.approx(200.0)
    window.sliders["u_max"].set_val(2.0)
    window.advance(3)
    assert np.all(np.abs(window.scenario.last.u) <= 2.0 + 1e-12)


def test_buttons_reset_and_add(window):
    window.advance(10)
    n = len(window.scenario.obstacles)
    window.add_obstacle()
    assert len(window.scenario.obstacles) == n + 1
    window.reset()
    np.testing.assert_array_equal(window.scenario.x, window.scenario.config.start)
    window.toggle_pause()
    x = window.scenario.x.copy()
    window.advance(3)
    np.testing.assert_array_equal(window.scenario.x, x)


def test_readouts_show_the_four_metrics(window):
    window.advance(2)
    labels = window.readout_labels.get_text().splitlines()
    values = window.readout.get_text().splitlines()
    assert labels == ["min h(x)", "status", "‖u − u_nom‖", "deadlock resolutions"]
    assert len(values) == len(labels)
    assert values[1] == window.scenario.last.status.label


@pytest.mark.parametrize("demo", ["point-robot", "double-integrator", "rise-observer"])
def test_readouts_fit_the_window_at_its_default_size(demo):
    """Every status label, the longest included, ends inside the figure, beside its name."""
    with open_window(demo, dpi=None) as win:  # the window's default size
        fig = win.fig
        win.advance(3)
        renderer = fig.canvas.get_renderer()
        names = win.readout_labels.get_window_extent(renderer)
        for status in SafetyStatus:
            win.readout.set_text("\n".join([status.label] * len(win.scenario.readouts())))
            values = win.readout.get_window_extent(renderer)
            assert values.x1 <= fig.bbox.width, f"{demo}: {status.label!r} is cut"
            assert values.x0 >= names.x1, f"{demo}: values overlap the names"
        assert win.readout.get_fontsize() >= 7


def test_frozen_window_draws_its_artists():
    with open_window("point-robot", dpi=40) as win:
        fig = win.fig
        win.advance(20)
        assert all(a.get_animated() for a in win._animated)
        win.freeze()
        assert not any(a.get_animated() for a in win._animated)
        fig.canvas.draw()
        image = np.asarray(fig.canvas.buffer_rgba())
        status = plt.matplotlib.colors.to_rgba(win.scenario.last.status.color)
        target = (np.array(status[:3]) * 255).round()
        assert np.any(np.all(np.abs(image[..., :3] - target) <= 2, axis=-1)), "no robot drawn"


def test_double_integrator_window_sliders_and_readouts():
    with open_window("double-integrator") as win:
        win.advance(5)
        for key, value in (("alpha1", 3.0), ("alpha2", 1.5), ("u_max", 1.0), ("v_max", 1.0)):
            win.sliders[key].set_val(value)
            assert getattr(win.scenario.config, key) == pytest.approx(value)
        win.advance(5)
        assert np.all(np.abs(win.scenario.last.u) <= 1.0 + 1e-12)
        text = win.readout_labels.get_text()
        assert "min h0" in text and "min h1" in text and "speed" in text
        mouse(win, "button_press_event", 2.0, 2.0)
        np.testing.assert_allclose(win.scenario.goal, [2.0, 2.0], atol=1e-6)
        center = win.scenario.obstacles.centers[1].copy()
        mouse(win, "button_press_event", *center)
        mouse(win, "motion_notify_event", 1.0, 2.2)
        np.testing.assert_allclose(win.scenario.obstacles.centers[1], [1.0, 2.2], atol=1e-6)


def test_rise_observer_window_toggles_drags_the_robot_and_draws_the_field():
    with open_window("rise-observer") as win:
        assert win.overlay is not None and win.overlay.artists[0] in win._animated
        names = win.scenario.disturbance_names
        assert names
        before = win.scenario.disturbance_enabled(names[0])
        win.toggle(names[0])
        assert win.scenario.disturbance_enabled(names[0]) is (not before)
        assert win.buttons[names[0]].label.get_text().endswith("on" if not before else "off")
        position = np.asarray(win.scenario.scene().position)
        mouse(win, "button_press_event", *position)
        mouse(win, "motion_notify_event", position[0] + 0.5, position[1] + 0.3)
        mouse(win, "button_release_event", position[0] + 0.5, position[1] + 0.3)
        np.testing.assert_allclose(
            win.scenario.scene().position, position + np.array([0.5, 0.3]), atol=1e-6
        )
        win.sliders["beta"].set_val(2.0)
        assert win.scenario.config.beta == pytest.approx(2.0)
        win.advance(3)
        assert "‖d‖ actual" in win.readout_labels.get_text()
        assert win.readout.get_text().count("m/s") >= 3


def test_a_value_outside_a_slider_range_widens_the_slider():
    """`cbfdocs play point-robot --set alpha=25`: the slider shows 25, not its top (10)."""
    spec = get_demo("point-robot")
    config = dataclasses.replace(spec.config_cls(), alpha=25.0, rho=None)
    with open_window(spec, config=config) as win:
        slider = win.sliders["alpha"]
        assert slider.val == 25.0 and slider.valmax == 25.0 and slider.valmin == 0.1
        assert win.sliders["rho"].valtext.get_text() == "off"
        slider.set_val(12.0)
        assert win.scenario.config.alpha == 12.0


def test_a_refused_choice_or_value_shows_what_runs_and_says_why_inside_the_figure():
    """The Robotarium certificate refuses 800 agents: the radio goes back to the filter that
    runs, and the n slider back to the count that runs; the message is inside the figure
    and goes at the next accepted change."""
    with open_window("multi-agent", dpi=50) as window:
        radio = window.selectors["filter"]
        choices = [label.get_text() for label in radio.labels]
        window.sliders["n"].set_val(800)
        assert window.scenario.config.n == 800
        radio.set_active(choices.index("robotarium"))
        assert window.scenario.config.filter == "decentralized"
        assert radio.value_selected == "decentralized"  # not the refused "robotarium"
        text = window.message.get_text()
        assert text.startswith("refused: ") and "robotarium" in text
        window.fig.canvas.draw()
        box = window.message.get_window_extent()
        assert box.x1 <= window.fig.bbox.width and box.y0 >= 0
        window.sliders["n"].set_val(50)
        assert window.message.get_text() == ""  # an accepted change clears it
        radio.set_active(choices.index("robotarium"))
        assert window.scenario.config.filter == "robotarium"
        window.sliders["n"].set_val(800)  # refused now: the slider shows the 50 that run
        assert window.scenario.config.n == 50 and window.sliders["n"].val == 50
        assert "refused: " in window.message.get_text()


@pytest.mark.parametrize("demo", ["herding", "double-integrator", "point-robot"])
def test_every_slider_lies_inside_the_window(demo):
    with open_window(demo, dpi=50) as window:
        for key, slider in window.sliders.items():
            box = slider.ax.get_position()
            assert box.y0 >= 0.0 and box.y1 <= 1.0, key


def test_window_hints_name_what_a_drag_moves():
    with open_window("connectivity", dpi=50) as window:
        assert "move an agent" in window.ax.get_title() and "obstacle" not in window.ax.get_title()


def test_the_herding_window_keeps_a_fleeing_flock_in_view():
    with open_window("herding", dpi=50) as window:
        window.advance(250)
        (x0, x1), (y0, y1) = window.ax.get_xlim(), window.ax.get_ylim()
        x = window.scenario.x
        assert np.all((x[:, 0] >= x0) & (x[:, 0] <= x1) & (x[:, 1] >= y0) & (x[:, 1] <= y1))

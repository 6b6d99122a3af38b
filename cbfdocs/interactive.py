"""``cbfdocs play DEMO``: the interactive window.

Click to set the goal, drag obstacles, move the sliders, pick a choice (a demo's selectors,
e.g. demo 6's filter), reset, add an obstacle. The scene is
drawn by the same :class:`~cbfdocs.viz.SceneRenderer` as the gallery animations, and the
scenario is the same stepping object the CLI and the tests run. :class:`PlayWindow` works on
any matplotlib canvas, so tests drive it headlessly with synthesised events on Agg. For N
agents (demo 5) a click moves the group goal, a drag moves an agent, and the demo's selectors
(radio buttons) pick the scenario and the filter.
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

import numpy as np
from matplotlib.backend_bases import Event, MouseEvent
from matplotlib.figure import Figure
from matplotlib.widgets import Button, RadioButtons, Slider

from .errors import CbfdocsError, DefectError, NoDisplayError
from .params import apply_overrides
from .scenarios import DemoSpec, get_demo
from .status import SafetyStatus
from .viz.scene import ROBOT_RADIUS, SceneRenderer

__all__ = ["PlayWindow", "play"]

FRAME_MS = 33
#: Left edge of the readouts (figure fraction); they must end before the right edge.
READOUT_X = 0.695
_READOUT_RIGHT = 0.995
_READOUT_FONT_SIZES = (9.0, 8.5, 8.0, 7.5, 7.0)


class PlayWindow:
    """An interactive scenario in a matplotlib figure.

    Parameters
    ----------
    spec : DemoSpec
        The demo (its sliders come from here).
    scenario : object
        The running scenario (``step``, ``scene``, ``readouts``, ``set_goal``,
        ``move_obstacle``, ``add_obstacle``, ``set_params``, ``reset``). A scenario whose
        draggable items are not circles (demo 6's gates) also has ``handle_at(x, y)``; one
        whose scene needs other :class:`~cbfdocs.viz.SceneRenderer` options (the cruise
        control's car-sized markers, its own legend) has a ``scene_options`` dict of them.
    fig : matplotlib.figure.Figure, optional
        Figure to draw in (a new one by default).
    xlim, ylim : tuple of float, optional
        View limits (m).
    """

    def __init__(
        self,
        spec: DemoSpec,
        scenario: Any,
        fig: Figure | None = None,
        xlim: tuple[float, float] = (-5.5, 5.5),
        ylim: tuple[float, float] = (-3.0, 3.0),
    ) -> None:
        if fig is None:
            import matplotlib.pyplot as plt

            fig = plt.figure(figsize=(11, 6.5), facecolor="white")
        self.fig = fig
        self.spec = spec
        self.scenario = scenario
        self.ax = fig.add_axes((0.06, 0.36, 0.62, 0.58))
        agents = self.scenario.scene().agent_status is not None
        limits = scenario.view_limits()  # N agents, the road: the arena follows the layout
        if limits is not None:
            xlim, ylim = limits
        options = scenario.scene_options  # e.g. the cruise control's cars
        self.renderer = SceneRenderer(
            self.ax,
            xlim,
            ylim,
            velocity=self.scenario.scene().velocity is not None,
            agents=agents,
            **options,
        )
        hint = scenario.window_hint or f"click: set goal · {scenario.drag_hint}"
        self.ax.set_title(f"{spec.title}\n{hint}", fontsize=10)
        # a demo with more readouts starts them higher; selectors go under the readouts
        top = scenario.readout_top or (0.60 if spec.selectors else 0.40)
        self.readout_labels = fig.text(READOUT_X, top, "", fontsize=9, va="top", ha="left")
        self.readout = fig.text(READOUT_X, top, "", family="monospace", fontsize=9, va="top")
        # a refused action (a slider value, a choice, a button) is said here, inside the
        # figure and wrapped, until the next accepted one
        self.message = fig.text(0.01, 0.008, "", fontsize=8, color="#d62728", va="bottom")
        self.overlay = scenario.window_overlay(self.ax, xlim, ylim)  # e.g. demo 3's field
        self.sliders = self._make_sliders()
        self.selectors = self._make_selectors()
        self.buttons = self._make_buttons()
        self.paused = False
        self._dragging: int | None = None
        self._dragging_robot = False
        self._dragging_agent: int | None = None
        self._background: Any = None
        self._animated = [*self.renderer.artists, self.readout_labels, self.readout]
        if self.overlay is not None:
            self._animated += self.overlay.artists
        for artist in self._animated:
            artist.set_animated(True)
        canvas = fig.canvas
        canvas.mpl_connect("button_press_event", self._on_press)
        canvas.mpl_connect("motion_notify_event", self._on_motion)
        canvas.mpl_connect("button_release_event", self._on_release)
        canvas.mpl_connect("draw_event", self._on_draw)
        self.fit_readouts()
        self.render()

    # ------------------------------------------------------------------------ widgets

    def _make_sliders(self) -> dict[str, Slider]:
        """One slider per :class:`~cbfdocs.scenarios.SliderSpec`, showing the value in force.

        A starting value outside the slider's usual range (``--set alpha=25``) widens the
        slider to include it rather than pinning it at an end.
        """
        sliders = {}
        pitch = min(0.05, 0.21 / max(1, len(self.spec.sliders) - 1))  # all above y = 0.03
        for row, spec in enumerate(self.spec.sliders):
            ax = self.fig.add_axes((0.12, 0.24 - pitch * row, 0.45, min(0.03, 0.7 * pitch)))
            value = vars(self.scenario.config)[spec.key]
            low, high = spec.low, spec.high
            if value is not None:
                low, high = min(low, float(value)), max(high, float(value))
            start = low if value is None else float(value)
            step = 1 if spec.integer else None
            slider = Slider(ax, spec.key, low, high, valinit=start, valstep=step)
            slider.on_changed(partial(self.set_param, spec.key))
            if value is None and spec.off_at_low:
                slider.valtext.set_text("off")
            sliders[spec.key] = slider
        return sliders

    def _make_selectors(self) -> dict[str, RadioButtons]:
        """One column of radio buttons per selector of the demo (e.g. demo 5's scenarios)."""
        selectors = {}
        for col, spec in enumerate(self.spec.selectors):
            height = 0.035 * (len(spec.choices) + 1)
            ax = self.fig.add_axes((0.70 + 0.15 * col, 0.41 - height, 0.14, height))
            ax.set_title(spec.key, fontsize=8, loc="left")
            current = vars(self.scenario.config)[spec.key]
            active = spec.choices.index(current) if current in spec.choices else 0
            radio = RadioButtons(ax, spec.choices, active=active)
            for label in radio.labels:
                label.set_fontsize(7)
            radio.on_clicked(partial(self.set_choice, spec.key))
            selectors[spec.key] = radio
        return selectors

    def _make_buttons(self) -> dict[str, Button]:
        buttons = {}
        actions: list[tuple[str, Callable[[], None]]] = [("Reset", self.reset)]
        if self.scenario.obstacles_editable:
            actions.append(("Add obstacle", self.add_obstacle))
        actions.append(("Pause", self.toggle_pause))
        for col, (label, action) in enumerate(actions):
            ax = self.fig.add_axes((0.70 + 0.095 * col, 0.06, 0.09, 0.06))
            button = Button(ax, label)
            button.on_clicked(partial(_call_ignoring_event, action))
            buttons[label] = button
        names = self.scenario.disturbance_names
        width = min(0.09, 0.285 / max(1, len(names)) - 0.005)  # one row, whatever the count
        for col, name in enumerate(names):
            ax = self.fig.add_axes((0.70 + (width + 0.005) * col, 0.14, width, 0.06))
            button = Button(ax, self._toggle_label(name))
            if len(names) > 3:  # narrower buttons
                button.label.set_fontsize(8)
            button.on_clicked(partial(_call_ignoring_event, partial(self.toggle, name)))
            buttons[name] = button
        # a demo's own buttons (demo 4: feedback, network shape, rebuild), one row above;
        # each action returns the button's new label, or None to keep it
        extra: dict[str, Callable[[], str | None]] = self.scenario.window_buttons()
        width = min(0.09, 0.285 / max(1, len(extra)) - 0.005)
        for col, (label, press) in enumerate(extra.items()):
            ax = self.fig.add_axes((0.70 + (width + 0.005) * col, 0.22, width, 0.06))
            button = Button(ax, label)
            button.label.set_fontsize(8)
            button.on_clicked(partial(_call_ignoring_event, partial(self.press, label, press)))
            buttons[label] = button
        return buttons

    def press(self, key: str, action: Callable[[], str | None]) -> None:
        """Run a demo's own button action and relabel the button (see ``window_buttons``).

        An action the demo refuses (a :class:`~cbfdocs.errors.CbfdocsError`) is shown under
        the plot, as an invalid slider value is.
        """
        try:
            label = action()
        except CbfdocsError as exc:
            self.refuse(exc)
            label = None
        else:
            self.refuse(None)
        if label is not None:
            self.buttons[key].label.set_text(label)
        self.render()

    def _toggle_label(self, name: str) -> str:
        on = self.scenario.disturbance_enabled(name)
        return f"{name}: {'on' if on else 'off'}"

    # ------------------------------------------------------------------------ actions

    def set_param(self, key: str, value: float) -> None:
        """Set a scenario parameter from a slider (invalid values are shown, not raised)."""
        spec = next(s for s in self.spec.sliders if s.key == key)
        off = spec.off_at_low and value <= self.sliders[key].valmin
        new: float | None = None if off else float(value)
        if new is None:
            self.sliders[key].valtext.set_text("off")
        try:
            self.scenario.set_params(**{key: round(value) if spec.integer else new})
        except CbfdocsError as exc:
            self.refuse(exc)
            self._show_value_in_force(key)
        else:
            self.refuse(None)
        self._follow_view()

    def set_choice(self, key: str, choice: str | None) -> None:
        """Set a choice of the scenario from a selector (invalid values are shown, not raised).

        Parameters
        ----------
        key : str
            The configuration field (see :class:`~cbfdocs.scenarios.SelectorSpec`).
        choice : str
            The word picked.
        """
        try:
            self.scenario.set_params(**{key: choice})
        except CbfdocsError as exc:
            self.refuse(exc)
            self._show_choice_in_force(key)
        else:
            self.refuse(None)
        self._follow_view()
        self.render()

    def refuse(self, error: Exception | None) -> None:
        """Say why an action was refused, under the controls (None: clear the message).

        Parameters
        ----------
        error : Exception or None
            The refusal (its message names the parameter and the valid range).
        """
        text = "" if error is None else "\n".join(textwrap.wrap(f"refused: {error}", 150))
        if text != self.message.get_text():
            self.message.set_text(text)
            self._background = None  # the message is drawn with the static parts

    def _show_value_in_force(self, key: str) -> None:
        """Move a slider back to the value the scenario runs with (after a refusal)."""
        slider, value = self.sliders[key], vars(self.scenario.config)[key]
        slider.eventson = False
        try:
            if value is None:
                slider.set_val(slider.valmin)
                slider.valtext.set_text("off")
            else:
                slider.set_val(float(value))
        finally:
            slider.eventson = True

    def _show_choice_in_force(self, key: str) -> None:
        """Select the choice the scenario runs with again (after a refusal)."""
        radio, value = self.selectors[key], vars(self.scenario.config)[key]
        choices = [label.get_text() for label in radio.labels]
        if value in choices:
            radio.eventson = False
            try:
                radio.set_active(choices.index(value))
            finally:
                radio.eventson = True

    def _follow_view(self) -> None:
        """Refit the view to a scenario that describes its arena (N agents); redraw fully."""
        limits = self.scenario.view_limits()
        if limits is None:
            return
        (x0, x1), (y0, y1) = limits
        if (x0, x1) != self.ax.get_xlim() or (y0, y1) != self.ax.get_ylim():
            self.ax.set_xlim(x0, x1)
            self.ax.set_ylim(y0, y1)
            self._background = None

    def reset(self) -> None:
        """Restart the scenario from its start."""
        self.scenario.reset()
        self.render()

    def add_obstacle(self) -> None:
        """Add an obstacle at the centre of the view."""
        (x0, x1), (y0, y1) = self.ax.get_xlim(), self.ax.get_ylim()
        try:
            self.scenario.add_obstacle(((x0 + x1) / 2, (y0 + y1) / 2), 0.4)
        except CbfdocsError as exc:  # e.g. a demo without obstacles to add
            self.refuse(exc)
        else:
            self.refuse(None)
        self.render()

    def toggle(self, name: str) -> None:
        """Switch a disturbance of the scenario on or off (demo 3)."""
        self.scenario.toggle_disturbance(name)
        for other in self.scenario.disturbance_names:  # one may turn another off
            self.buttons[other].label.set_text(self._toggle_label(other))
        self.render()

    def freeze(self) -> Figure:
        """Stop blitting: every artist is drawn by a plain draw (for a still picture).

        Returns
        -------
        matplotlib.figure.Figure
            The window's figure, ready for ``savefig``.
        """
        self.render()
        for artist in self._animated:
            artist.set_animated(False)
        return self.fig

    def toggle_pause(self) -> None:
        """Pause or resume the simulation."""
        self.paused = not self.paused

    def advance(self, steps: int = 1) -> None:
        """Step the scenario (unless paused) and redraw.

        A defect (see :class:`~cbfdocs.errors.DefectError`) pauses the window and shows its
        message under the plot instead of ending in a traceback.
        """
        if not self.paused:
            try:
                for _ in range(steps):
                    self.scenario.step()
            except DefectError as exc:
                self.paused = True
                self.ax.set_xlabel(f"paused: {exc}", fontsize=7, wrap=True)
            self._widen_view_to_agents()
        self.render()

    def _widen_view_to_agents(self) -> None:
        """Widen the view (never narrow it) when agents leave it: a fleeing flock stays in
        sight. Only a scenario that describes its arena (N agents) has one to follow."""
        limits = self.scenario.view_limits()
        if limits is None:
            return
        (x0, x1), (y0, y1) = limits
        (a0, a1), (b0, b1) = self.ax.get_xlim(), self.ax.get_ylim()
        wider = (min(x0, a0), max(x1, a1)), (min(y0, b0), max(y1, b1))
        if wider != ((a0, a1), (b0, b1)):
            self.ax.set_xlim(*wider[0])
            self.ax.set_ylim(*wider[1])
            self._background = None

    # ------------------------------------------------------------------------- events

    def obstacle_at(self, x: float, y: float) -> int | None:
        """Index of the obstacle (safe disc) under a point, or None.

        A scenario with ``handle_at(x, y)`` (demo 6: its gates) says itself what a press at
        the point grabs; ``move_obstacle`` then drags that item.
        """
        return self.scenario.handle_at(x, y)

    def _on_press(self, event: Event) -> None:
        if not isinstance(event, MouseEvent) or event.inaxes is not self.ax:
            return
        if event.xdata is None or event.ydata is None:
            return
        hit = self.obstacle_at(event.xdata, event.ydata)
        agent = self._agent_at(event.xdata, event.ydata)
        if agent is not None:
            self._dragging_agent = agent
        elif self._grabs_robot(event.xdata, event.ydata):
            self._dragging_robot = True
        elif hit is None:
            self.scenario.set_goal((event.xdata, event.ydata))
        else:
            self._dragging = hit
        self.render()

    def _agent_at(self, x: float, y: float) -> int | None:
        """The agent under a press, for scenarios of N agents (demo 5), else None."""
        return self.scenario.agent_at(x, y)

    def _grabs_robot(self, x: float, y: float) -> bool:
        """A press on the robot of a scenario that can be repositioned (demo 3) drags it."""
        if not self.scenario.robot_draggable:
            return False
        position = np.asarray(self.scenario.scene().position)
        return bool(np.hypot(x - position[0], y - position[1]) <= 2.5 * ROBOT_RADIUS)

    def _on_motion(self, event: Event) -> None:
        dragging = self._dragging is not None or self._dragging_robot
        dragging = dragging or self._dragging_agent is not None
        if not dragging or not isinstance(event, MouseEvent):
            return
        if event.inaxes is self.ax and event.xdata is not None and event.ydata is not None:
            point = (event.xdata, event.ydata)
            if self._dragging_agent is not None:
                self.scenario.move_agent(self._dragging_agent, point)
            elif self._dragging_robot:
                self.scenario.set_position(point)
            elif self._dragging is not None:
                self.scenario.move_obstacle(self._dragging, point)
            self.render()

    def _on_release(self, event: Event) -> None:
        self._dragging = None
        self._dragging_robot = False
        self._dragging_agent = None

    def _on_draw(self, event: Event) -> None:
        canvas: Any = self.fig.canvas  # Agg-based canvases can blit
        self._background = canvas.copy_from_bbox(self.fig.bbox)
        self._draw_animated()

    # ------------------------------------------------------------------------ drawing

    def fit_readouts(self) -> float:
        """Place the readouts in two columns (names, values) that fit the figure's width.

        The values column starts after the longest name; the font shrinks (down to 7 pt)
        until the longest value, or the longest status label a value can become, ends inside
        the figure.

        Returns
        -------
        float
            The font size chosen (points).
        """
        names, values = self._readout_texts()
        widest = "\n".join([*values, *(s.label for s in SafetyStatus)])
        renderer = self.fig.canvas.get_renderer()  # type: ignore[attr-defined]
        width = self.fig.bbox.width
        size = _READOUT_FONT_SIZES[-1]
        for size in _READOUT_FONT_SIZES:
            self.readout_labels.set_fontsize(size)
            self.readout.set_fontsize(size)
            self.readout_labels.set_text("\n".join(names))
            names_px = self.readout_labels.get_window_extent(renderer).width
            value_x = READOUT_X + (names_px + 0.8 * size) / width
            self.readout.set_x(value_x)
            self.readout.set_text(widest)
            right = self.readout.get_window_extent(renderer).x1 / width
            if right <= _READOUT_RIGHT:
                break
        return size

    def readout_text(self) -> str:
        """The readouts as shown, one ``name value`` line each (the two columns joined).

        Returns
        -------
        str
            For example ``"min h(x) +5.370 m²"`` and ``"status nominal (filter inactive)"``
            on two lines.
        """
        names = self.readout_labels.get_text().splitlines()
        values = self.readout.get_text().splitlines()
        return "\n".join(f"{n} {v}" for n, v in zip(names, values, strict=False))

    def _readout_texts(self) -> tuple[list[str], list[str]]:
        readouts = self.scenario.readouts()
        return list(readouts), [str(v) for v in readouts.values()]

    def render(self) -> None:
        """Update the artists and blit them over the cached background."""
        self.renderer.update(self.scenario.scene())
        if self.overlay is not None:
            self.overlay.show_scenario(self.scenario)
        names, values = self._readout_texts()
        self.readout_labels.set_text("\n".join(names))
        self.readout.set_text("\n".join(values))
        canvas: Any = self.fig.canvas
        if self._background is None:
            canvas.draw()  # triggers _on_draw, which caches the background
            return
        canvas.restore_region(self._background)
        self._draw_animated()
        canvas.blit(self.fig.bbox)

    def _draw_animated(self) -> None:
        for artist in self._animated:
            self.fig.draw_artist(artist)


def _call_ignoring_event(action: Callable[[], None], _event: Any) -> None:
    action()


def check_interactive_backend() -> None:
    """Raise unless matplotlib can open a window here (a display and a GUI backend).

    Raises
    ------
    NoDisplayError
        With the backend in use and what to do, when it cannot show a window (no display,
        ``MPLBACKEND=Agg``): ``plt.show()`` would return at once and the command would
        end silently.
    """
    import matplotlib
    from matplotlib.backends import BackendFilter, backend_registry

    backend = matplotlib.get_backend()
    headless = backend_registry.list_builtin(BackendFilter.NON_INTERACTIVE)
    if backend.lower() in {name.lower() for name in headless}:
        raise NoDisplayError(
            f"play needs a window, but matplotlib's backend is {backend!r} (no "
            "display here?): run it on a desktop, or set MPLBACKEND to a GUI backend "
            "such as TkAgg or QtAgg"
        )


def play(demo: str, overrides: Sequence[str] = ()) -> PlayWindow:
    """Open the interactive window of a demo and run it until the window closes.

    Parameters
    ----------
    demo : str
        Demo name.
    overrides : sequence of str
        ``KEY=VALUE`` pairs for the starting configuration.
    """
    import matplotlib.pyplot as plt

    spec = get_demo(demo)
    scenario = spec.make(apply_overrides(spec.config_cls(), overrides))
    check_interactive_backend()
    window = PlayWindow(spec, scenario)
    timer = window.fig.canvas.new_timer(interval=FRAME_MS)
    timer.add_callback(window.advance)
    timer.start()
    window.timer = timer  # type: ignore[attr-defined]
    plt.show()
    return window

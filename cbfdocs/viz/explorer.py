r"""The in-page explorer: a small grid of runs, computed at build time, explored in the browser.

A gallery script (or anyone) builds an :class:`Explorer` from a demo and two or three
:class:`Parameter`\ s with a few values each, for example :math:`\alpha \times r_{safe}` for
demo 1. Every combination is run once through the demo's scenario, and the page gets:

* the scene, drawn from the same :data:`~cbfdocs.viz.style.SCENE_STYLE` as the mp4 and the
  ``cbfdocs play`` window (obstacles, safe-set boundaries, robots coloured by status, trails,
  nominal and filtered arrows, the demo's overlays);
* a time scrubber with play/pause and speed;
* one slider or selector per parameter, which switches to the matching precomputed run (a
  goal picker too: a click on the scene snaps to the nearest precomputed goal);
* the readouts of ``cbfdocs play`` at the cursor: the texts of the scenario's ``readouts()``,
  recorded at every frame (:class:`ReadoutRecorder`), so the names and formats are the
  window's own;
* the status strip and the demo's metric plots, with a cursor that follows the time.

The figure is a Bokeh document (standalone, no server), its callbacks are the small
``explorer.js`` that ships with this package, and the runs travel in one data file per
explorer, quantised (:mod:`cbfdocs.viz.encoding`). On the site, :meth:`Explorer.publish`
writes that file and an HTML fragment that the ``cbfdocs-explorer`` directive places in a
page (see ``docs/design_notes.md``); anywhere else :meth:`Explorer.save` writes one
self-contained HTML file.

Frames hold a list of robots (one for demos 1-3, N for multi-agent demos): positions,
statuses and inputs are arrays of shape ``(frames, robots, ...)``.
"""

from __future__ import annotations

import dataclasses
import html
import itertools
import json
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ..sim import Trajectory, simulate
from .encoding import encode_texts, pack_uint8, quantise
from .style import SCENE_STYLE

__all__ = [
    "AgentMarks",
    "ArrowLayer",
    "Explorer",
    "GraphLayer",
    "Line",
    "Option",
    "Panel",
    "Parameter",
    "ReadoutRecorder",
    "RecordedRun",
    "RegionLayer",
    "active_rows",
    "choice",
    "config_choice",
    "explorer_dir",
    "goal_picker",
    "numeric",
    "readout_label",
    "record",
]

#: Environment variable naming the directory :meth:`Explorer.publish` writes to (the Sphinx
#: build sets it; see ``docs/_ext/explorer_embed.py``).
EXPLORER_DIR_ENV = "CBFDOCS_EXPLORER_DIR"
ParameterKind = Literal["slider", "choice", "goal"]
JS_FILE = Path(__file__).with_name("explorer.js")
CSS_FILE = Path(__file__).with_name("explorer.css")


# ----------------------------------------------------------------------------- parameters


@dataclass(frozen=True)
class Option:
    """One value of a parameter: what it is called and how it changes the configuration.

    Attributes
    ----------
    label : str
        Shown on the slider or button.
    overrides : dict
        Configuration fields this value sets.
    point : tuple of float or None
        Where a goal picker shows it (m).
    """

    label: str
    overrides: Mapping[str, Any]
    point: tuple[float, float] | None = None


@dataclass(frozen=True)
class Parameter:
    """A control of the explorer: a slider, a selector or a goal picker over a few options.

    Attributes
    ----------
    name : str
        Key of the parameter in the data file.
    label : str
        Title of the control.
    options : tuple of Option
        Its values.
    default : int
        Index of the option shown first.
    kind : {"slider", "choice", "goal"}
        Slider over ordered numbers, buttons for words, or clicks on the scene.
    """

    name: str
    label: str
    options: tuple[Option, ...]
    default: int = 0
    kind: ParameterKind = "slider"

    def __post_init__(self) -> None:
        if not self.options:
            raise ValueError(f"parameter {self.name!r} needs at least one option")
        if not 0 <= self.default < len(self.options):
            raise ValueError(
                f"default={self.default} of parameter {self.name!r} is out of range: "
                f"must be in [0, {len(self.options) - 1}]"
            )


def _default_index(values: Sequence[Any], default: Any) -> int:
    if default is None:
        return len(values) // 2
    if default not in values:
        raise ValueError(f"default={default!r} is not one of the values {list(values)!r}")
    return list(values).index(default)


def numeric(
    key: str | Sequence[str],
    values: Sequence[float],
    *,
    label: str | None = None,
    unit: str = "",
    default: float | None = None,
) -> Parameter:
    """A slider over a few values of a numeric configuration field (or of several at once).

    Parameters
    ----------
    key : str or sequence of str
        Configuration field, e.g. ``"alpha"``; several fields all take each value (e.g.
        ``("alpha1", "alpha2")``).
    values : sequence of float
        The values, in slider order.
    label : str, optional
        Title of the slider (default: the field names).
    unit : str, optional
        Unit shown after each value.
    default : float, optional
        Value shown first (default: the middle one).

    Returns
    -------
    Parameter
        A slider.
    """
    keys = (key,) if isinstance(key, str) else tuple(key)
    suffix = f" {unit}" if unit else ""
    options = tuple(Option(f"{v:g}{suffix}", dict.fromkeys(keys, v)) for v in values)
    name = "-".join(keys)
    return Parameter(name, label or " = ".join(keys), options, _default_index(values, default))


def choice(
    name: str,
    options: Mapping[str, Mapping[str, Any]],
    *,
    label: str | None = None,
    default: str | None = None,
) -> Parameter:
    """Buttons over named presets, each a set of configuration fields.

    Parameters
    ----------
    name : str
        Key of the parameter.
    options : dict of str to dict
        Button label to the configuration fields it sets.
    label : str, optional
        Title of the buttons (default: ``name``).
    default : str, optional
        Preset shown first (default: the first).

    Returns
    -------
    Parameter
        A selector.
    """
    labels = list(options)
    index = 0 if default is None else _default_index(labels, default)
    opts = tuple(Option(text, dict(overrides)) for text, overrides in options.items())
    return Parameter(name, label or name, opts, index, "choice")


def config_choice(
    config_cls: type,
    key: str,
    *,
    label: str | None = None,
    default: str | None = None,
    labels: Mapping[str, str] | None = None,
) -> Parameter:
    """Buttons over every valid word of a ``choice`` field of a configuration.

    The words come from the field's :func:`~cbfdocs.params.setting` declaration, so the
    explorer follows the scenario when a choice is added or renamed.

    Parameters
    ----------
    config_cls : type
        A configuration dataclass, e.g. ``RiseObserverConfig``.
    key : str
        Its field, e.g. ``"filter"``.
    label : str, optional
        Title of the buttons (default: ``key``).
    default : str, optional
        Word shown first (default: the field's default).
    labels : dict of str to str, optional
        Button text of each word, in words a reader knows (``{"mcbf": "matrix CBF"}``); a
        word without one shows as itself.

    Returns
    -------
    Parameter
        A selector.
    """
    found = {f.name: f for f in dataclasses.fields(config_cls)}
    if key not in found or not found[key].metadata.get("choices"):
        raise ValueError(f"{config_cls.__name__} has no choice field {key!r}")
    words = tuple(found[key].metadata["choices"])
    first = str(found[key].default) if default is None else default
    names = dict(labels or {})
    if first not in words:
        raise ValueError(f"default={first!r} is not one of the values {list(words)!r}")
    shown = {names.get(w, w): {key: w} for w in words}
    if len(shown) != len(words):
        raise ValueError(f"labels {names!r} give two words of {key!r} the same button")
    return choice(key, shown, label=label, default=names.get(first, first))


def goal_picker(
    points: Sequence[tuple[float, float]], *, key: str = "goal", default: int = 0
) -> Parameter:
    """Goals to click on: a click on the scene selects the nearest of ``points``.

    Parameters
    ----------
    points : sequence of (float, float)
        Precomputed goals (m).
    key : str, optional
        Configuration field of the goal.
    default : int, optional
        Index of the goal shown first.

    Returns
    -------
    Parameter
        A goal picker.
    """
    options = tuple(
        Option(f"({x:g}, {y:g})", {key: (float(x), float(y))}, (float(x), float(y)))
        for x, y in points
    )
    return Parameter(key, "goal", options, default, "goal")


# ------------------------------------------------------------------------------ recording


class ReadoutRecorder:
    """A scenario that also records its ``readouts()`` texts, once per trajectory row.

    It forwards everything to the scenario, so it runs through :func:`cbfdocs.sim.simulate`
    or any other loop that calls ``reset``, ``step`` and ``final_record``. Row ``k`` of the
    trajectory gets the texts the ``cbfdocs play`` window shows after step ``k`` (the state
    it reached and the status of that step); the final row repeats the last step's.

    Parameters
    ----------
    scenario : object
        Anything with ``reset``, ``step``, ``final_record`` and ``readouts``.
    """

    def __init__(self, scenario: Any) -> None:
        self.scenario = scenario
        self.readouts: list[dict[str, str]] = []

    def __getattr__(self, name: str) -> Any:
        return getattr(self.scenario, name)

    def reset(self) -> None:
        """Reset the scenario and forget the recorded texts."""
        self.scenario.reset()
        self.readouts = []

    def step(self) -> Any:
        """Step the scenario and record its readouts."""
        record = self.scenario.step()
        self.readouts.append(dict(self.scenario.readouts()))
        return record

    def final_record(self) -> Any:
        """The scenario's final record; its row repeats the last readouts."""
        record = self.scenario.final_record()
        self.readouts.append(
            dict(self.readouts[-1]) if self.readouts else dict(self.scenario.readouts())
        )
        return record


@dataclass(frozen=True)
class ArrowLayer:
    """Arrows a demo adds to the scene (e.g. the disturbance field of demo 3).

    Attributes
    ----------
    name : str
        Layer of :data:`~cbfdocs.viz.style.SCENE_STYLE` that styles them.
    points : numpy.ndarray, shape (k, 2) or (rows, k, 2)
        Tails (m), fixed or per trajectory row.
    vectors : numpy.ndarray, shape (rows, k, 2)
        Arrows per trajectory row, in the units the layer's ``scale`` turns into metres.
    scale : float
        Metres drawn per unit of ``vectors``.
    """

    name: str
    points: np.ndarray
    vectors: np.ndarray
    scale: float = SCENE_STYLE.arrow_scale


@dataclass(frozen=True)
class RegionLayer:
    """Rectangles a demo draws under its robots (a pen, a wall and its gates).

    Attributes
    ----------
    name : str
        Layer of :data:`~cbfdocs.viz.style.SCENE_STYLE` that styles them (``"pen"``,
        ``"wall"``, ``"gate"``).
    rects : numpy.ndarray, shape (k, 4)
        Rectangles ``(x0, y0, x1, y1)`` (m), fixed over the run.
    """

    name: str
    rects: np.ndarray


@dataclass(frozen=True)
class GraphLayer:
    """Weighted edges between agents, and the range disc of one agent (demo 7's network).

    Attributes
    ----------
    pairs : numpy.ndarray, shape (k, 2)
        Agent indices of every possible edge.
    weights : numpy.ndarray, shape (rows, k)
        Each edge's weight per trajectory row as a share of the largest weight, in
        ``[0, 1]``; 0 where there is no edge. Wider and darker lines for larger shares.
    color : str
        Colour of the edges and the disc.
    centre : int or None
        Agent at the centre of the range disc (None: no disc).
    radius : numpy.ndarray, shape (rows,), or None
        Radius of the disc per row (m).
    label, disc_label : str
        Legend entries of the edges and the disc.
    """

    pairs: np.ndarray
    weights: np.ndarray
    color: str
    centre: int | None = None
    radius: np.ndarray | None = None
    label: str = "edge (wider: larger weight)"
    disc_label: str = "range"


@dataclass(frozen=True)
class AgentMarks:
    """Agents drawn apart from the rest: a dark rim (demo 7's leader, demo 8's dogs).

    Attributes
    ----------
    indices : tuple of int
        The marked agents.
    label : str
        Their legend entry, e.g. ``"dog (dark rim)"``.
    others : str
        Legend entry of the other agents (empty: none).
    others_scale : float
        Size of the other agents relative to the marked ones (demo 8's sheep are smaller).
    """

    indices: tuple[int, ...]
    label: str
    others: str = ""
    others_scale: float = 1.0


#: Builds a demo's extra layers from its scenario (after the run) and trajectory.
Overlay = Callable[
    [Any, Trajectory], Sequence["ArrowLayer | RegionLayer | GraphLayer | AgentMarks"]
]


@dataclass(frozen=True)
class RecordedRun:
    """One run of the grid: its trajectory, its readouts per row and its overlays.

    Attributes
    ----------
    trajectory : Trajectory
        The recorded run.
    readouts : list of dict of str
        The scenario's readouts per row.
    overlays : list of ArrowLayer
        Extra arrows per row.
    goal_tol : float
        Distance that counts as reaching the goal (m), for trimming the idle tail.
    regions : list of RegionLayer
        Rectangles under the robots.
    graph : GraphLayer or None
        Edges between the agents.
    marks : AgentMarks or None
        Agents drawn apart from the rest.
    """

    trajectory: Trajectory
    readouts: list[dict[str, str]]
    overlays: list[ArrowLayer] = field(default_factory=list)
    goal_tol: float = 0.05
    regions: list[RegionLayer] = field(default_factory=list)
    graph: GraphLayer | None = None
    marks: AgentMarks | None = None


#: Runs a scenario for a number of steps, e.g. :func:`cbfdocs.sim.simulate`.
Runner = Callable[[Any, int], Trajectory]


def record(
    scenario: Any, steps: int, runner: Runner | None = None, overlay: Overlay | None = None
) -> RecordedRun:
    """Run ``scenario`` through ``runner`` and keep its readouts, one per row.

    Parameters
    ----------
    scenario : object
        A demo scenario (with ``readouts``).
    steps : int
        Steps to run.
    runner : callable, optional
        ``runner(scenario, steps) -> Trajectory`` (default :func:`cbfdocs.sim.simulate`).
    overlay : callable, optional
        ``overlay(scenario, trajectory) -> list of ArrowLayer and RegionLayer``. A pen the
        scenario records (``trajectory.extras["regions"]``, as demo 5's shepherding does)
        is added as a ``"pen"`` region without one.

    Returns
    -------
    RecordedRun
        The run.
    """
    recorder = ReadoutRecorder(scenario)
    traj = (runner or simulate)(recorder, steps)
    extra = list(overlay(scenario, traj)) if overlay is not None else []
    arrows = [layer for layer in extra if isinstance(layer, ArrowLayer)]
    regions = [layer for layer in extra if isinstance(layer, RegionLayer)]
    graph = next((layer for layer in extra if isinstance(layer, GraphLayer)), None)
    marks = next((layer for layer in extra if isinstance(layer, AgentMarks)), None)
    if "regions" in traj.extras and not any(r.name == "pen" for r in regions):
        pen = np.asarray(traj.extras["regions"][0], dtype=float).reshape(-1, 4)
        regions.append(RegionLayer("pen", pen))
    tol = float(getattr(getattr(scenario, "config", None), "goal_tol", 0.05))
    return RecordedRun(traj, recorder.readouts, arrows, tol, regions, graph, marks)


def active_rows(traj: Trajectory, goal_tol: float = 0.05, linger: float = 0.5) -> int:
    """Rows worth showing: up to ``linger`` seconds after every robot reached its goal, or
    after the last row in which a robot still moved (a robot stuck for good).

    Parameters
    ----------
    traj : Trajectory
        A recorded run.
    goal_tol : float, optional
        Distance that counts as reached (m).
    linger : float, optional
        Seconds kept after the robots settle.

    Returns
    -------
    int
        The number of rows to keep (at least 2).
    """
    positions = _positions(traj)
    goals = _goals(traj)
    distance = np.linalg.norm(positions - goals, axis=-1).max(axis=1)
    reached = np.flatnonzero(distance < goal_tol)
    if reached.size:
        end = int(reached[0])
    else:
        moved = np.linalg.norm(np.diff(positions, axis=0), axis=-1).max(axis=1)
        moving = np.flatnonzero(moved > 1e-4)  # more than 0.1 mm in a step
        end = int(moving[-1]) + 1 if moving.size else 0
    extra = round(linger / traj.dt) if traj.dt > 0 else 0
    return int(min(len(traj), max(end + extra + 1, 2)))


# --------------------------------------------------------------------------- panels


@dataclass(frozen=True)
class Line:
    """One curve of a metric panel.

    Attributes
    ----------
    key : str
        Series name (a key of what the panel's ``series`` function returns).
    label : str
        Legend text.
    color : str
        Line colour.
    dash : bool
        Dashed line (bounds, limits).
    """

    key: str
    label: str
    color: str
    dash: bool = False


@dataclass(frozen=True)
class Panel:
    """A metric plot over time under the scene, with a cursor at the current time.

    Attributes
    ----------
    ylabel : str
        Axis label, with units.
    lines : tuple of Line
        Its curves.
    zero_line : bool
        Draw the safety line ``y = 0``.
    """

    ylabel: str
    lines: tuple[Line, ...]
    zero_line: bool = False


#: Series of a run for the metric panels: name -> one value per trajectory row.
SeriesFunction = Callable[[Trajectory], Mapping[str, np.ndarray]]


# ------------------------------------------------------------------------------- frames


def _positions(traj: Trajectory) -> np.ndarray:
    """Robot positions per row, shape ``(rows, robots, 2)``.

    A trajectory of N robots may say so with a ``positions`` array of that shape; otherwise
    a state ``x`` of shape ``(rows, robots, n)`` holds N robots and one of shape
    ``(rows, n)`` one robot, position first.
    """
    given = getattr(traj, "positions", None)
    if given is not None:
        return np.asarray(given, dtype=float)
    x = np.asarray(traj.x)
    return x[:, None, :2] if x.ndim == 2 else x[:, :, :2]


def _per_robot(values: np.ndarray, robots: int) -> np.ndarray:
    """Per-row vectors as ``(rows, robots, 2)``."""
    v = np.asarray(values, dtype=float)
    return v.reshape(v.shape[0], robots, 2)


def _goals(traj: Trajectory) -> np.ndarray:
    robots = _positions(traj).shape[1]
    return _per_robot(traj.goal, robots)


def _status(traj: Trajectory) -> np.ndarray:
    """Statuses per row and robot, ``(rows, robots)``: a per-robot ``statuses`` array if the
    trajectory has one, else ``status`` (one column for one robot)."""
    given = getattr(traj, "statuses", None)
    if given is None:
        given = getattr(traj, "agent_status", None)  # N agents (demos 5, 7, 8)
    status = np.asarray(traj.status if given is None else given, dtype=int)
    robots = _positions(traj).shape[1]
    if status.ndim == 1:
        return np.repeat(status[:, None], robots, axis=1)
    return status


def _velocity(traj: Trajectory) -> np.ndarray | None:
    x = np.asarray(traj.x)
    if x.ndim == 2:
        return x[:, None, 2:4] if x.shape[1] >= 4 else None
    return x[:, :, 2:4] if x.shape[2] >= 4 else None


def _obstacles(traj: Trajectory, rows: np.ndarray) -> tuple[list[list[float]], bool]:
    """Obstacle rows ``(cx, cy, r, r_safe)``: one list if fixed over ``rows``, else per row."""
    obs = np.asarray(traj.obstacles)[rows].reshape(len(rows), -1, 4)
    first = obs[0][~np.isnan(obs[0, :, 0])]
    same = np.allclose(np.nan_to_num(obs), np.nan_to_num(obs[0]), atol=1e-9)
    return np.round(first, 4).tolist(), not same


def _widen(
    view: tuple[tuple[float, float], tuple[float, float]], aspect: float
) -> tuple[tuple[float, float], tuple[float, float]]:
    """``view`` grown about its centre to height/width ``aspect``."""
    (x0, x1), (y0, y1) = view
    width, height = x1 - x0, y1 - y0
    if height < aspect * width:
        height = aspect * width
    else:
        width = height / aspect
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    return (cx - width / 2, cx + width / 2), (cy - height / 2, cy + height / 2)


def _round_view(limits: tuple[float, float]) -> list[float]:
    return [round(float(limits[0]), 3), round(float(limits[1]), 3)]


@dataclass(frozen=True)
class _Encoded:
    payload: dict[str, Any]
    end_time: float


def _encode_run(
    run: RecordedRun,
    values: Mapping[str, np.ndarray],
    keys: Sequence[str],
    max_frames: int,
    readout_names: Sequence[str],
) -> _Encoded:
    traj = run.trajectory
    kept = active_rows(traj, run.goal_tol)
    rows = np.unique(np.linspace(0, kept - 1, min(kept, max_frames)).round().astype(int))
    positions = _positions(traj)
    robots = positions.shape[1]
    payload: dict[str, Any] = {
        "frames": len(rows),
        "robots": robots,
        "t": quantise(traj.t[rows]),
        "pos": quantise(positions[rows]),
        "status": pack_uint8(_status(traj)[rows]),
        "unom": quantise(_per_robot(traj.u_nom, robots)[rows]),
        "u": quantise(_per_robot(traj.u, robots)[rows]),
    }
    goals = _goals(traj)[rows]
    payload["goal"] = (
        np.round(goals[0], 4).tolist()
        if np.allclose(goals, goals[0])
        else {"frames": quantise(goals)}
    )
    velocity = _velocity(traj)
    if velocity is not None:
        payload["vel"] = quantise(velocity[rows])
    obstacles, moving = _obstacles(traj, rows)
    payload["obstacles"] = obstacles
    if moving:
        payload["obstacle_frames"] = quantise(np.nan_to_num(traj.obstacles[rows]))
    payload["series"] = {key: quantise(np.asarray(values[key], dtype=float)[rows]) for key in keys}
    payload["readouts"] = [
        encode_texts([run.readouts[int(k)].get(name, "") for k in rows]) for name in readout_names
    ]
    if "agent_radius" in traj.extras:  # each agent's safety disc, as the mp4 draws it
        payload["agent_radius"] = round(float(np.asarray(traj.extras["agent_radius"])[0]), 4)
    payload["overlays"] = [_encode_overlay(layer, rows) for layer in run.overlays]
    payload["regions"] = [
        {"layer": layer.name, "rects": np.round(layer.rects, 4).tolist()} for layer in run.regions
    ]
    if run.graph is not None:
        graph = run.graph
        payload["graph"] = {
            "pairs": np.asarray(graph.pairs, dtype=int).tolist(),
            "w": quantise(np.clip(np.asarray(graph.weights, dtype=float)[rows], 0.0, 1.0)),
            "centre": graph.centre,
            "radius": None if graph.radius is None else quantise(np.asarray(graph.radius)[rows]),
        }
    if run.marks is not None:
        payload["marks"] = {
            "indices": [int(i) for i in run.marks.indices],
            "others_scale": float(run.marks.others_scale),
        }
    return _Encoded(payload, float(traj.t[rows[-1]]))


def _encode_overlay(layer: ArrowLayer, rows: np.ndarray) -> dict[str, Any]:
    points = np.asarray(layer.points, dtype=float)
    vectors = np.asarray(layer.vectors, dtype=float)[rows] * layer.scale
    out: dict[str, Any] = {"layer": layer.name, "k": int(vectors.shape[1])}
    if points.ndim == 2:
        out["points"] = np.round(points, 4).tolist()
    else:
        out["point_frames"] = quantise(points[rows])
    if np.allclose(vectors, vectors[:1], atol=1e-9):
        out["vec"] = quantise(vectors[:1])  # the same arrows in every frame: stored once
        out["static"] = True
    else:
        out["vec"] = quantise(vectors)
    return out


# ----------------------------------------------------------------------------- explorer


class Explorer:
    """Precomputed runs over a grid of parameters, to explore in a web page.

    Parameters
    ----------
    name : str
        Identifier (letters, digits, ``-``), also the name of its files.
    title : str
        Shown above the scene.
    parameters : sequence of Parameter
        The controls, in order.
    runs : dict
        Option indices (one per parameter) to the :class:`RecordedRun` of that combination.
        Every combination must be present.
    panels : sequence of Panel
        Metric plots under the scene.
    series : callable
        ``series(trajectory) -> {name: values per row}`` for the panels' lines.
    view : tuple, optional
        ``((x_min, x_max), (y_min, y_max))`` of the scene (default: everything in the runs).
    max_frames : int, optional
        Frames kept per run (rows are subsampled evenly).
    caption : str, optional
        One line under the title: what to look at. A theory page may show the explorer
        before it defines anything, so the line says it in plain words.
    """

    def __init__(
        self,
        name: str,
        title: str,
        parameters: Sequence[Parameter],
        runs: Mapping[tuple[int, ...], RecordedRun],
        *,
        panels: Sequence[Panel],
        series: SeriesFunction,
        view: tuple[tuple[float, float], tuple[float, float]] | None = None,
        max_frames: int = 240,
        caption: str = "",
    ) -> None:
        if not name or not all(c.isalnum() or c == "-" for c in name):
            raise ValueError(f"explorer name {name!r} must be letters, digits and '-'")
        self.name = name
        self.title = title
        self.caption = caption
        self.parameters = tuple(parameters)
        grid = set(itertools.product(*(range(len(p.options)) for p in self.parameters)))
        missing = grid - set(runs)
        if missing:
            raise ValueError(f"explorer {name!r}: no run for option indices {sorted(missing)[:3]}")
        self.runs = dict(runs)
        self.panels = tuple(panels)
        self.series = series
        self.max_frames = int(max_frames)
        #: A view given by the caller holds for every run, and so does the view of
        #: single-robot runs (a goal picker's scene must not move); otherwise each
        #: multi-agent run gets its own (:meth:`run_view`), of the same shape.
        self.fixed_view = view is not None or all(
            _positions(run.trajectory).shape[1] == 1 for run in self.runs.values()
        )
        self.view = view or self._view()
        if not self.fixed_view:
            self.view = self._shared_shape(self.view)
        self._series: dict[tuple[int, ...], Mapping[str, np.ndarray]] = {}

    # ------------------------------------------------------------------ construction

    @classmethod
    def from_grid(
        cls,
        demo: str,
        parameters: Sequence[Parameter],
        *,
        steps: int | None = None,
        base: Mapping[str, Any] | None = None,
        runner: Runner | None = None,
        overlay: Overlay | None = None,
        panels: Sequence[Panel] | None = None,
        series: SeriesFunction | None = None,
        title: str | None = None,
        name: str | None = None,
        view: tuple[tuple[float, float], tuple[float, float]] | None = None,
        max_frames: int = 240,
        caption: str = "",
    ) -> Explorer:
        """Run a registered demo once per combination of the parameters' options.

        Parameters
        ----------
        demo : str
            Command-line name of the demo (see ``cbfdocs list``).
        parameters : sequence of Parameter
            The controls; each option's ``overrides`` change the configuration.
        steps : int, optional
            Steps per run (default: the demo's ``cbfdocs run`` default).
        base : dict, optional
            Configuration fields shared by every run.
        runner : callable, optional
            ``runner(scenario, steps) -> Trajectory`` (default :func:`cbfdocs.sim.simulate`),
            e.g. to switch disturbances on during a run.
        overlay : callable, optional
            The demo's extra arrows, ``overlay(scenario, trajectory)``.
        panels, series : optional
            Metric plots and their series (default: the demo's, from
            :func:`cbfdocs.viz.explorer_panels.demo_panels`).
        title, name : str, optional
            Title and identifier (default: the demo's title and name).
        view : tuple, optional
            Scene limits (default: everything in the runs).
        max_frames : int, optional
            Frames kept per run.
        caption : str, optional
            One line under the title: what to look at.

        Returns
        -------
        Explorer
            With one run per combination.
        """
        from ..scenarios import get_demo
        from .explorer_panels import demo_panels

        spec = get_demo(demo)
        if panels is None or series is None:
            default_panels, default_series = demo_panels(demo)
            panels = default_panels if panels is None else panels
            series = default_series if series is None else series
        runs: dict[tuple[int, ...], RecordedRun] = {}
        for combo in itertools.product(*(range(len(p.options)) for p in parameters)):
            overrides = dict(base or {})
            for param, index in zip(parameters, combo, strict=True):
                overrides.update(param.options[index].overrides)
            scenario = spec.make(spec.config_cls(**overrides))
            runs[combo] = record(scenario, steps or spec.steps, runner, overlay)
        return cls(
            name or demo,
            title or spec.title,
            parameters,
            runs,
            panels=panels,
            series=series,
            view=view,
            max_frames=max_frames,
            caption=caption,
        )

    def _shared_shape(
        self, union: tuple[tuple[float, float], tuple[float, float]]
    ) -> tuple[tuple[float, float], tuple[float, float]]:
        """The union of the runs, widened to the mean shape of the runs (geometric mean of
        their height/width), so that no run fills only a strip of the scene."""
        shapes = []
        for run in self.runs.values():
            (x0, x1), (y0, y1) = self._view([run], goals=False)
            shapes.append((y1 - y0) / (x1 - x0))
        return _widen(union, float(np.exp(np.mean(np.log(shapes)))))

    def run_view(self, combo: tuple[int, ...]) -> tuple[tuple[float, float], tuple[float, float]]:
        """The scene limits of one run: what it uses, widened to the scene's aspect ratio.

        Multi-agent layouts differ in size (a swap within 5 m, a pen 20 m wide): each run is
        shown filling the scene rather than in a corner of the largest.

        Parameters
        ----------
        combo : tuple of int
            Option indices of the run.

        Returns
        -------
        tuple
            ``((x_min, x_max), (y_min, y_max))``.
        """
        if self.fixed_view:
            return self.view
        (gx0, gx1), (gy0, gy1) = self.view
        return _widen(self._view([self.runs[combo]], goals=False), (gy1 - gy0) / (gx1 - gx0))

    def _view(
        self, runs: Sequence[RecordedRun] | None = None, *, goals: bool = True
    ) -> tuple[tuple[float, float], tuple[float, float]]:
        lows, highs = [], []
        for run in self.runs.values() if runs is None else runs:
            traj = run.trajectory
            pos = _positions(traj).reshape(-1, 2)
            obs = np.asarray(traj.obstacles).reshape(-1, 4)
            obs = obs[~np.isnan(obs[:, 0])]
            pts = [pos, _goals(traj).reshape(-1, 2)]
            if len(obs):
                pts += [obs[:, :2] - obs[:, 3:4], obs[:, :2] + obs[:, 3:4]]
            pts += [layer.rects.reshape(-1, 2) for layer in run.regions]
            allpts = np.concatenate(pts)
            lows.append(allpts.min(axis=0))
            highs.append(allpts.max(axis=0))
        for param in self.parameters if goals else ():
            for option in param.options:
                if option.point is not None:
                    lows.append(np.asarray(option.point))
                    highs.append(np.asarray(option.point))
        lo = np.min(lows, axis=0) - 0.4
        hi = np.max(highs, axis=0) + 0.4
        return (float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1]))

    # ------------------------------------------------------------------------ data

    def run_series(self, combo: tuple[int, ...]) -> Mapping[str, np.ndarray]:
        """The panels' series of one run (computed once).

        Parameters
        ----------
        combo : tuple of int
            Option indices of the run.

        Returns
        -------
        dict
            Series name to one value per trajectory row.
        """
        if combo not in self._series:
            self._series[combo] = self.series(self.runs[combo].trajectory)
        return self._series[combo]

    def panel_limits(self) -> list[tuple[float, float]]:
        """The y-axis limits of each panel, over every run, so that runs compare on one axis.

        Returns
        -------
        list of tuple of float
            ``(low, high)`` per panel; a zero line is always inside.
        """
        limits = []
        for panel in self.panels:
            values = [
                np.asarray(self.run_series(combo)[line.key], dtype=float)
                for combo in self.runs
                for line in panel.lines
            ]
            flat = np.concatenate(values) if values else np.zeros(1)
            flat = flat[np.isfinite(flat)]
            lo, hi = (float(flat.min()), float(flat.max())) if flat.size else (0.0, 1.0)
            if panel.zero_line:
                lo = min(lo, 0.0)
            pad = 0.06 * (hi - lo) if hi > lo else 0.5
            limits.append((lo - pad, hi + pad))
        return limits

    @property
    def has_velocity(self) -> bool:
        """Whether the runs carry a velocity (second-order robots)."""
        return any(_velocity(run.trajectory) is not None for run in self.runs.values())

    @property
    def overlay_layers(self) -> list[str]:
        """Names of the demo's extra arrow layers, in order of appearance."""
        names: list[str] = []
        for run in self.runs.values():
            names += [layer.name for layer in run.overlays if layer.name not in names]
        return names

    @property
    def has_obstacles(self) -> bool:
        """Whether any run has a circular obstacle (else the legend leaves them out)."""
        return any(
            np.isfinite(np.asarray(run.trajectory.obstacles, dtype=float)).any()
            for run in self.runs.values()
        )

    @property
    def has_agent_discs(self) -> bool:
        """Whether the runs draw each agent's safety disc (multi-agent demos)."""
        return any("agent_radius" in run.trajectory.extras for run in self.runs.values())

    @property
    def graph(self) -> GraphLayer | None:
        """The edge layer of the runs (the first run's), if they have one."""
        return next((r.graph for r in self.runs.values() if r.graph is not None), None)

    @property
    def marks(self) -> AgentMarks | None:
        """The marked agents of the runs (the first run's), if any."""
        return next((r.marks for r in self.runs.values() if r.marks is not None), None)

    @property
    def region_layers(self) -> list[str]:
        """Names of the demo's region layers (pen, wall, gates), in order of appearance."""
        names: list[str] = []
        for run in self.runs.values():
            names += [layer.name for layer in run.regions if layer.name not in names]
        return names

    @property
    def readout_labels(self) -> list[str]:
        """The readouts' names as the page shows them (:func:`readout_label`)."""
        return [readout_label(name) for name in self.readout_names]

    @property
    def readout_names(self) -> list[str]:
        """The readouts' names, in the scenario's order."""
        names: list[str] = []
        for run in self.runs.values():
            for row in run.readouts[:1]:
                names += [n for n in row if n not in names]
        return names

    def payload(self) -> dict[str, Any]:
        """Everything the browser needs, as JSON-able values (see :mod:`.encoding`).

        Returns
        -------
        dict
            Style, view, parameters, panels, readout names and the encoded runs, keyed by
            their option indices joined with commas.
        """
        keys = [line.key for panel in self.panels for line in panel.lines]
        names = self.readout_names
        runs, end = {}, 0.0
        for combo, run in self.runs.items():
            values = self.run_series(combo)
            encoded = _encode_run(run, values, keys, self.max_frames, names)
            if not self.fixed_view:
                x_lim, y_lim = self.run_view(combo)
                encoded.payload["view"] = {"x": _round_view(x_lim), "y": _round_view(y_lim)}
            runs[",".join(map(str, combo))] = encoded.payload
            end = max(end, encoded.end_time)
        return {
            "version": 1,
            "name": self.name,
            "title": self.title,
            "style": SCENE_STYLE.as_dict(),
            "view": {"x": _round_view(self.view[0]), "y": _round_view(self.view[1])},
            "end_time": round(end, 6),
            "parameters": [
                {
                    "name": p.name,
                    "label": p.label,
                    "kind": p.kind,
                    "default": p.default,
                    "options": [o.label for o in p.options],
                    "points": [o.point for o in p.options] if p.kind == "goal" else None,
                }
                for p in self.parameters
            ],
            "panels": [
                {
                    "ylabel": panel.ylabel,
                    "zero": panel.zero_line,
                    "lines": [dataclasses.asdict(line) for line in panel.lines],
                }
                for panel in self.panels
            ],
            "readouts": [readout_label(n) for n in names],
            "overlay_layers": self.overlay_layers,
            "runs": runs,
        }

    def data_script(self) -> str:
        """The data file: one ``<script src>``-loadable JavaScript statement.

        A script, not JSON fetched at run time: ``fetch()`` of a local file fails under
        ``file://``, a script tag does not.

        Returns
        -------
        str
            ``window.cbfdocsExplorerData[name] = {...};``
        """
        body = json.dumps(self.payload(), separators=(",", ":"), allow_nan=False)
        return (
            "window.cbfdocsExplorerData = window.cbfdocsExplorerData || {};\n"
            f"window.cbfdocsExplorerData[{json.dumps(self.name)}] = {body};\n"
        )

    # ------------------------------------------------------------------------ output

    def fragment(self, data_src: str | None) -> str:
        """The HTML that shows the explorer (Bokeh's scripts must be loaded by the page).

        Parameters
        ----------
        data_src : str or None
            URL of the data file, or None to inline the data.

        Returns
        -------
        str
            A ``<div>`` with the figure, the data script and Bokeh's embedding script.
        """
        from .explorer_bokeh import build_document

        script, div = build_document(self)
        data = (
            f'<script src="{html.escape(data_src)}"></script>'
            if data_src is not None
            else f"<script>{self.data_script()}</script>"
        )
        noscript = (
            "<noscript><p>The explorer needs JavaScript; the video below shows the "
            "default run.</p></noscript>"
        )
        return (
            f'<div class="cbfdocs-explorer" data-explorer="{html.escape(self.name)}">'
            f"{data}{div}{script}{noscript}</div>"
        )

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write one self-contained HTML file (Bokeh, the explorer's script and its data).

        Parameters
        ----------
        path : str or path-like
            Where to write.

        Returns
        -------
        pathlib.Path
            The file; open it in any browser, no network needed.
        """
        from bokeh.resources import INLINE

        out = Path(path)
        page = (
            "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
            f"<title>{html.escape(self.title)}</title>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"{INLINE.render_js()}<script>{JS_FILE.read_text(encoding='utf-8')}</script>"
            f"<style>{CSS_FILE.read_text(encoding='utf-8')}</style>"
            f"</head><body><h1>{html.escape(self.title)}</h1>{self.fragment(None)}</body></html>"
        )
        out.write_text(page, encoding="utf-8")
        return out

    def publish(self, directory: str | os.PathLike[str] | None = None) -> Path:
        """Write the data file and the HTML fragment a page embeds.

        On the site the Sphinx build names the directory (environment variable
        ``CBFDOCS_EXPLORER_DIR``), and a page shows the explorer with the directive
        ``.. cbfdocs-explorer:: NAME``. Outside a build, and without ``directory``, this
        writes a self-contained ``NAME-explorer.html`` (see :meth:`save`) instead.

        Parameters
        ----------
        directory : str or path-like, optional
            Where to write ``NAME.js`` and ``NAME.html``.

        Returns
        -------
        pathlib.Path
            The fragment, or the self-contained page.
        """
        target = directory or os.environ.get(EXPLORER_DIR_ENV)
        if not target:
            return self.save(f"{self.name}-explorer.html")
        folder = Path(target)
        folder.mkdir(parents=True, exist_ok=True)
        (folder / f"{self.name}.js").write_text(self.data_script(), encoding="utf-8")
        fragment = folder / f"{self.name}.html"
        fragment.write_text(self.fragment(DATA_SRC_PLACEHOLDER), encoding="utf-8")
        return fragment


_GREEK = {"lambda": "λ", "alpha": "α", "theta": "θ", "delta": "δ", "eps": "ε", "sigma": "σ"}
_SUBSCRIPTS = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")


def readout_label(name: str) -> str:
    """A readout's name in the page's spelling: ``"lambda_2"`` as ``"λ₂"``, ``"Min
    Distance"`` as ``"min distance"`` (the window's names are ASCII and title-cased).

    Parameters
    ----------
    name : str
        The name the scenario's ``readouts()`` gives.

    Returns
    -------
    str
        The label.
    """
    words = []
    for word in name.split(" "):
        base, _, sub = word.partition("_")
        if base in _GREEK and (not sub or sub.isdigit()):
            word = _GREEK[base] + sub.translate(_SUBSCRIPTS)
        elif len(word) > 1 and word[0].isupper() and word[1:].islower():
            word = word.lower()  # "Min Distance" -> "min distance"; "QP", "CBF" stay
        words.append(word)
    return " ".join(words)


#: Where :meth:`Explorer.publish` puts the data URL; the directive fills it in per page.
DATA_SRC_PLACEHOLDER = "@CBFDOCS_EXPLORER_DATA@"


def explorer_dir() -> Path | None:
    """The directory explorers are published to in this build (None outside a build).

    Returns
    -------
    pathlib.Path or None
        From the ``CBFDOCS_EXPLORER_DIR`` environment variable.
    """
    value = os.environ.get(EXPLORER_DIR_ENV)
    return Path(value) if value else None

"""The Bokeh document of an :class:`~cbfdocs.viz.explorer.Explorer`: figures, widgets, callbacks.

Every model starts empty; the browser fills them from the explorer's data file through
``explorer.js`` (``window.cbfdocsExplorer``), once when the document is ready and then on
every change of a widget. Models that the script updates are named ``<role>`` in the
``models`` dictionary passed to every callback.
"""

from __future__ import annotations

import html
from typing import TYPE_CHECKING, Any

from .style import SCENE_STYLE

if TYPE_CHECKING:
    from .explorer import Explorer

__all__ = ["SPEEDS", "build_document", "legend_html"]

#: Playback speeds offered (simulated seconds per second).
SPEEDS = ("0.25×", "0.5×", "1×", "2×", "4×")
SCENE_WIDTH = 720
#: Rim of marked agents (demo 7's leader, demo 8's dogs).
MARK_RIM = "#111111"
PANEL_HEIGHT = 150
FONT = "10pt"
_ARROW_LAYERS = ("nominal", "filtered", "velocity")
#: Overlay arrows drawn under the robots (a disturbance or drift field).
_UNDER_LAYERS = ("field", "drift", "learned")
#: Styles of the readout table; Bokeh draws its widgets in a shadow DOM, out of the page's CSS.
READOUT_CSS = """
:host { width: 100%; }
table.cbfdocs-readouts { border-collapse: collapse; font-size: 13px; margin: 2px 0; }
.cbfdocs-readouts th, .cbfdocs-readouts td {
  padding: 1px 12px 1px 0; text-align: left; vertical-align: top; border: none;
}
.cbfdocs-readouts th { font-weight: 600; white-space: nowrap; }
.cbfdocs-readouts td { font-family: monospace; overflow-wrap: anywhere; }
.cbfdocs-run { font-size: 13px; }
.cbfdocs-caption { font-size: 14px; margin-top: 2px; color: #333; }
.cbfdocs-legend { font-size: 12px; line-height: 1.5; }
.cbfdocs-key { display: inline-block; margin-right: 12px; white-space: nowrap; }
"""


def _empty(*columns: str) -> Any:
    from bokeh.models import ColumnDataSource

    return ColumnDataSource({c: [] for c in columns})


def _style_axes(fig: Any) -> None:
    for axis in (fig.xaxis, fig.yaxis):
        axis.axis_label_text_font_size = FONT
        axis.major_label_text_font_size = "9pt"
        axis.axis_label_text_font_style = "normal"
    fig.background_fill_color = "white"
    fig.border_fill_color = "white"
    fig.toolbar.logo = None


def _arrow(fig: Any, layer: str, source: Any, head: int = 8) -> Any:
    from bokeh.models import Arrow, VeeHead

    style = SCENE_STYLE[layer]
    width = 1.2 if layer == "field" else 2.5
    arrow = Arrow(
        end=VeeHead(
            size=6 if layer == "field" else head,
            fill_color=style.color,
            line_color=style.color,
            fill_alpha=style.alpha,
            line_alpha=style.alpha,
        ),
        x_start="x0",
        y_start="y0",
        x_end="x1",
        y_end="y1",
        line_color=style.color,
        line_width=width,
        line_alpha=style.alpha,
        source=source,
        level="overlay" if layer != "field" else "underlay",
    )
    fig.add_layout(arrow)
    return arrow


def _robots(run: Any) -> int:
    x = run.trajectory.x
    return 1 if x.ndim == 2 else int(x.shape[1])


def _scene(explorer: Explorer, models: dict[str, Any]) -> Any:
    from bokeh.models import Label, Range1d
    from bokeh.plotting import figure

    (x0, x1), (y0, y1) = explorer.view
    frame_width = SCENE_WIDTH - 60
    frame_height = max(120, round(frame_width * (y1 - y0) / (x1 - x0)))
    models["scene_x"], models["scene_y"] = Range1d(x0, x1), Range1d(y0, y1)
    fig = figure(
        width=SCENE_WIDTH,
        height=frame_height + 50,
        x_range=models["scene_x"],
        y_range=models["scene_y"],
        sizing_mode="scale_width",
        tools="",
        toolbar_location=None,
        min_border_left=50,
        min_border_right=10,
        min_border_top=10,
        min_border_bottom=40,
        x_axis_label="x (m)",
        y_axis_label="y (m)",
        name="scene",
    )
    _style_axes(fig)
    fig.grid.grid_line_color = "#eeeeee"
    style = SCENE_STYLE
    models["regions"] = _empty("left", "right", "bottom", "top", "color", "edge", "alpha")
    fig.quad(
        left="left",
        right="right",
        bottom="bottom",
        top="top",
        source=models["regions"],
        fill_color="color",
        fill_alpha="alpha",
        line_color="edge",
    )
    obstacles = models["obstacles"] = _empty("x", "y", "r", "rs")
    fig.circle(
        "x",
        "y",
        radius="r",
        source=obstacles,
        fill_color=style["obstacle"].color,
        fill_alpha=style["obstacle"].alpha,
        line_color=style["obstacle"].edge,
    )
    fig.circle(
        "x",
        "y",
        radius="rs",
        source=obstacles,
        fill_color=None,
        line_color=style["margin"].color,
        line_dash="dashed",
        line_width=style["margin"].width,
    )
    for layer in _UNDER_LAYERS:
        models[layer] = _empty("x0", "y0", "x1", "y1")
        _arrow(fig, layer, models[layer])
    models["candidates"] = _empty("x", "y")
    fig.scatter(
        "x",
        "y",
        source=models["candidates"],
        marker="circle",
        size=8,
        fill_color="white",
        line_color=style["goal"].color,
        line_alpha=0.6,
    )
    models["trail"] = _empty("xs", "ys")
    fig.multi_line(
        "xs",
        "ys",
        source=models["trail"],
        line_color=style["trail"].color,
        line_width=style["trail"].width,
    )
    graph = explorer.graph
    models["edges"] = _empty("xs", "ys", "width", "alpha")
    models["range"] = _empty("x", "y", "r")
    edge_color = graph.color if graph is not None else style["trail"].color
    fig.multi_line(
        "xs",
        "ys",
        source=models["edges"],
        line_color=edge_color,
        line_width="width",
        line_alpha="alpha",
    )
    fig.circle(
        "x",
        "y",
        radius="r",
        source=models["range"],
        fill_color=None,
        line_color=edge_color,
        line_dash="dotted",
        line_width=1.5,
    )
    models["goal"] = _empty("x", "y")
    # Many agents: small, light stars under the agents (a swap's goals are the others'
    # starts, and 18 px stars hid the agents at t = 0).
    many = any(_robots(run) > 1 for run in explorer.runs.values())
    fig.scatter(
        "x",
        "y",
        source=models["goal"],
        marker="star",
        size=10 if many else 18,
        color=style["goal"].color,
        alpha=0.45 if many else 1.0,
    )
    for layer in _ARROW_LAYERS:
        models[layer] = _empty("x0", "y0", "x1", "y1")
        _arrow(fig, layer, models[layer])
    models["discs"] = _empty("x", "y", "r")
    fig.circle(
        "x",
        "y",
        radius="r",
        source=models["discs"],
        fill_color=None,
        line_color=style["margin"].color,
        line_dash="dashed",
        line_width=style["margin"].width,
    )
    # Each robot's size and rim come with its data: marked agents (a leader, the dogs) get a
    # dark rim, the others may be smaller (the sheep).
    models["robots"] = _empty("x", "y", "color", "r", "rim", "rim_width")
    fig.circle(
        "x",
        "y",
        radius="r",
        source=models["robots"],
        fill_color="color",
        line_color="rim",
        line_width="rim_width",
    )
    models["estimate"] = _empty("x0", "y0", "x1", "y1")
    _arrow(fig, "estimate", models["estimate"])
    models["clock"] = Label(
        x=8,
        y=8,
        x_units="screen",
        y_units="screen",
        text="t = 0.00 s",
        text_font_size="11pt",
        background_fill_color="white",
        background_fill_alpha=0.8,
    )
    fig.add_layout(models["clock"])
    return fig


def _status_strip(explorer: Explorer, models: dict[str, Any], x_range: Any) -> Any:
    from bokeh.models import Span
    from bokeh.plotting import figure

    fig = figure(
        width=SCENE_WIDTH,
        height=70,
        x_range=x_range,
        y_range=(0, 1),
        sizing_mode="stretch_width",
        tools="",
        toolbar_location=None,
        min_border_left=50,
        min_border_right=10,
        name="status-strip",
        title="safety status",
    )
    _style_axes(fig)
    fig.title.text_font_size = FONT
    fig.title.text_font_style = "normal"
    fig.yaxis.visible = False
    fig.grid.visible = False
    models["strip"] = _empty("left", "right", "color")
    fig.quad(
        left="left",
        right="right",
        bottom=0,
        top=1,
        color="color",
        source=models["strip"],
        line_width=0,
    )
    cursor = Span(location=0, dimension="height", line_color="black", line_width=2)
    fig.add_layout(cursor)
    models["cursors"].append(cursor)
    return fig


def _panel(
    index: int,
    panel: Any,
    models: dict[str, Any],
    x_range: Any,
    y_limits: tuple[float, float],
    last: bool,
) -> Any:
    from bokeh.models import Legend, Range1d, Span
    from bokeh.plotting import figure

    fig = figure(
        width=SCENE_WIDTH,
        height=PANEL_HEIGHT + (30 if last else 0),
        x_range=x_range,
        y_range=Range1d(*y_limits),
        sizing_mode="stretch_width",
        tools="",
        toolbar_location=None,
        min_border_left=50,
        min_border_right=10,
        y_axis_label=panel.ylabel,
        x_axis_label="time (s)" if last else None,
        name=f"panel-{index}",
    )
    _style_axes(fig)
    if not last:
        fig.xaxis.major_label_text_font_size = "0pt"
    source = _empty("t", *[line.key for line in panel.lines])
    models["panels"].append(source)
    items = []
    for line in panel.lines:
        renderer = fig.line(
            "t",
            line.key,
            source=source,
            line_color=line.color,
            line_width=2,
            line_dash="dashed" if line.dash else "solid",
        )
        items.append((line.label, [renderer]))
    if panel.zero_line:
        fig.add_layout(
            Span(location=0, dimension="width", line_color="#d62728", line_dash="dotted")
        )
    legend = Legend(
        items=items,
        location="top_right",
        label_text_font_size=FONT,
        background_fill_alpha=0.7,
        padding=4,
        spacing=0,
        orientation="horizontal" if len(items) > 1 else "vertical",
    )
    fig.add_layout(legend, "above")
    cursor = Span(location=0, dimension="height", line_color="black", line_width=2)
    fig.add_layout(cursor)
    models["cursors"].append(cursor)
    return fig


#: Buttons of a choice wrap onto a second line when the page is narrower than the group
#: (a phone), instead of running out of the explorer's box.
BUTTONS_CSS = """
:host { max-width: 100%; }
.bk-btn-group { flex-wrap: wrap; row-gap: 4px; }
.bk-btn-group > .bk-btn { flex: 1 0 auto; white-space: nowrap; }
"""
#: A control group is never narrower than this (px), nor wider than a phone's column.
CONTROL_MIN_WIDTH, CONTROL_MAX_MIN_WIDTH = 160, 330


def _natural_width(labels: list[str]) -> int:
    """About how wide a row of buttons with these labels is (px, 13 px font)."""
    return sum(7 * len(label) + 26 for label in labels)


def _parameter_widget(index: int, param: Any, callback: Any) -> Any:
    from bokeh.layouts import column
    from bokeh.models import CustomJSTickFormatter, Div, InlineStyleSheet, RadioButtonGroup, Slider

    labels = [o.label for o in param.options]
    # Controls sit side by side while they fit and wrap onto the next line when they do not:
    # each one asks for the width of its content (capped to a phone's column), so the row
    # wraps before two of them overlap.
    min_width = min(max(CONTROL_MIN_WIDTH, _natural_width(labels)), CONTROL_MAX_MIN_WIDTH)
    if param.kind == "slider":
        widget = Slider(
            start=0,
            end=max(1, len(labels) - 1),
            step=1,
            value=param.default,
            title=param.label,
            format=CustomJSTickFormatter(
                args={"labels": labels}, code="return labels[Math.round(tick)] ?? '';"
            ),
            name=f"param-{param.name}",
            sizing_mode="stretch_width",
            min_width=CONTROL_MIN_WIDTH,
            disabled=len(labels) == 1,
        )
        widget.js_on_change("value", callback)
        return widget
    if param.kind == "choice":
        buttons = RadioButtonGroup(
            labels=labels,
            active=param.default,
            name=f"param-{param.name}",
            sizing_mode="stretch_width",
            stylesheets=[InlineStyleSheet(css=BUTTONS_CSS)],
        )
        buttons.js_on_change("active", callback)
        return column(
            Div(text=param.label), buttons, sizing_mode="stretch_width", min_width=min_width
        )
    note = Div(
        text=f"goal: click the scene near a circle ({len(labels)} goals)",
        name=f"param-{param.name}",
    )
    return note


def _plain(label: str) -> str:
    """A legend label without its TeX (the legend is HTML): ``$\\hat d$`` becomes ``d̂``."""
    for tex, text in (("\\hat\\theta", "θ̂"), ("\\hat d", "d̂"), ("\\Phi", "Φ"), ("$", "")):
        label = label.replace(tex, text)
    return label


def _swatch(color: str, shape: str, dash: bool = False) -> str:
    if shape == "disc":
        return (
            f'<span style="display:inline-block;width:11px;height:11px;border-radius:50%;'
            f'background:{color};border:1px solid #000;vertical-align:middle"></span>'
        )
    if shape == "box":
        return (
            f'<span style="display:inline-block;width:14px;height:10px;'
            f'background:{color};border:1px solid #555;vertical-align:middle"></span>'
        )
    if shape == "ring":
        return (
            f'<span style="display:inline-block;width:11px;height:11px;border-radius:50%;'
            f'border:1.5px dashed {color};vertical-align:middle"></span>'
        )
    if shape == "rim":
        return (
            f'<span style="display:inline-block;width:11px;height:11px;border-radius:50%;'
            f'background:#2ca02c;border:3px solid {color};vertical-align:middle"></span>'
        )
    if shape == "small":
        return (
            f'<span style="display:inline-block;width:8px;height:8px;border-radius:50%;'
            f'background:{color};border:1px solid #666;vertical-align:middle"></span>'
        )
    if shape == "dotted-ring":
        return (
            f'<span style="display:inline-block;width:11px;height:11px;border-radius:50%;'
            f'border:1.5px dotted {color};vertical-align:middle"></span>'
        )
    if shape == "arrow":
        return f'<span style="color:{color};font-weight:bold">&#10230;</span>'
    if shape == "star":
        return f'<span style="color:{color}">&#9733;</span>'
    style = "dashed" if dash else "solid"
    return (
        f'<span style="display:inline-block;width:16px;border-top:2px {style} {color};'
        f'vertical-align:middle"></span>'
    )


def legend_html(explorer: Explorer) -> str:
    """The scene's legend, from :data:`~cbfdocs.viz.style.SCENE_STYLE`: every colour it uses.

    Parameters
    ----------
    explorer : Explorer
        Its runs decide which layers appear (velocity, overlays, goal picker).

    Returns
    -------
    str
        HTML, one entry per colour.
    """
    import html

    from ..status import SafetyStatus

    style = SCENE_STYLE
    accel = explorer.has_velocity
    entries = [(_swatch(s.color, "disc"), f"robot: {s.label}") for s in SafetyStatus]
    if explorer.has_obstacles:
        entries += [
            (_swatch(style["obstacle"].color, "disc"), style["obstacle"].label),
            (_swatch(style["margin"].color, "ring"), style["margin"].label),
        ]
    if explorer.has_agent_discs:  # two agents are safe while their discs do not overlap
        entries.append((_swatch(style["margin"].color, "ring"), "safety disc of an agent"))
    entries += [
        (_swatch(style["trail"].color, "line"), style["trail"].label),
        (_swatch(style["nominal"].color, "arrow"), style.input_label("nominal", accel)),
        (_swatch(style["filtered"].color, "arrow"), style.input_label("filtered", accel)),
        (_swatch(style["goal"].color, "star"), style["goal"].label),
    ]
    if accel:
        entries.append((_swatch(style["velocity"].color, "arrow"), style["velocity"].label))
    for name in explorer.region_layers:
        entries.append((_swatch(style[name].color, "box"), style[name].label))
    for name in explorer.overlay_layers:
        label = _plain(style[name].label)
        entries.append((_swatch(style[name].color, "arrow"), label))
    marks = explorer.marks
    if marks is not None:
        entries.append((_swatch(MARK_RIM, "rim"), marks.label))
        if marks.others:
            entries.append((_swatch("#2ca02c", "small"), marks.others))
    graph = explorer.graph
    if graph is not None:
        entries.append((_swatch(graph.color, "line"), graph.label))
        if graph.radius is not None:
            entries.append((_swatch(graph.color, "dotted-ring"), graph.disc_label))
    if any(p.kind == "goal" for p in explorer.parameters):
        entries.append(('<span style="color:#111">&#9675;</span>', "goals to click on"))
    items = "".join(
        f'<span class="cbfdocs-key">{swatch} {html.escape(label)}</span>'
        for swatch, label in entries
    )
    return f'<div class="cbfdocs-legend">{items}</div>'


def build_document(explorer: Explorer) -> tuple[str, str]:
    """Bokeh's embedding script and root ``<div>`` for an explorer.

    Parameters
    ----------
    explorer : Explorer
        What to show.

    Returns
    -------
    script, div : str
        Insert both into a page that loads BokehJS (core and widgets) and ``explorer.js``.
    """
    from bokeh.document import Document
    from bokeh.embed import components
    from bokeh.layouts import column, row
    from bokeh.models import Button, CustomJS, Div, InlineStyleSheet, Range1d, Select, Slider

    models: dict[str, Any] = {"cursors": [], "panels": []}
    name = explorer.name

    def callback(what: str) -> CustomJS:
        return CustomJS(
            args={"models": models},
            code=f"window.cbfdocsExplorer.handle({name!r}, {what!r}, cb_obj, models);",
        )

    scene = _scene(explorer, models)
    x_range = Range1d(0, 1)
    models["x_range"] = x_range
    strip = _status_strip(explorer, models, x_range)
    limits = explorer.panel_limits()
    panels = [
        _panel(i, panel, models, x_range, limits[i], i == len(explorer.panels) - 1)
        for i, panel in enumerate(explorer.panels)
    ]
    models["time"] = Slider(
        start=0,
        end=1,
        value=0,
        step=0.01,
        title="time (s)",
        format="0.00",
        sizing_mode="stretch_width",
        name="time",
    )
    models["play"] = Button(label="▶ play", width=90, name="play", button_type="success")
    models["speed"] = Select(
        options=list(SPEEDS), value="1×", width=80, name="speed", title="speed"
    )
    sheet = InlineStyleSheet(css=READOUT_CSS)
    models["readout"] = Div(
        text="", name="readout", sizing_mode="stretch_width", stylesheets=[sheet]
    )
    models["run_label"] = Div(
        text="", name="run-label", sizing_mode="stretch_width", stylesheets=[sheet]
    )
    widgets = [
        _parameter_widget(i, param, callback(f"param:{i}"))
        for i, param in enumerate(explorer.parameters)
    ]
    models["time"].js_on_change("value", callback("time"))
    models["play"].js_on_event("button_click", callback("play"))
    models["speed"].js_on_change("value", callback("speed"))
    scene.js_on_event("tap", callback("tap"))
    controls = row(
        models["play"],
        models["speed"],
        models["time"],
        sizing_mode="stretch_width",
        styles={"flex-wrap": "wrap", "align-items": "flex-end", "gap": "6px"},
    )
    params = row(
        *widgets,
        sizing_mode="stretch_width",
        styles={"flex-wrap": "wrap", "gap": "12px"},
    )
    heading = f"<strong>{html.escape(explorer.title)}</strong>"
    if explorer.caption:
        heading += f'<div class="cbfdocs-caption">{html.escape(explorer.caption)}</div>'
    title = Div(
        text=heading, sizing_mode="stretch_width", name="explorer-title", stylesheets=[sheet]
    )
    legend = Div(
        text=legend_html(explorer),
        name="legend",
        sizing_mode="stretch_width",
        stylesheets=[sheet],
    )
    layout = column(
        title,
        params,
        scene,
        legend,
        controls,
        models["run_label"],
        models["readout"],
        strip,
        *panels,
        sizing_mode="stretch_width",
        name=f"explorer-{name}",
        css_classes=["cbfdocs-explorer-root"],
    )
    doc = Document()
    doc.add_root(layout)
    doc.js_on_event("document_ready", callback("ready"))
    script, div = components(layout)
    return str(script), str(div)

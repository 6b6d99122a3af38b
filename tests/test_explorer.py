"""The in-page explorer: encodings, recorded readouts, the grid of runs, the shared scene style."""

from __future__ import annotations

import base64
import json

import matplotlib.pyplot as plt
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cbfdocs.scenarios.point_robot import PointRobot, PointRobotConfig
from cbfdocs.scenarios.rise_observer import RiseObserverConfig
from cbfdocs.sim import simulate
from cbfdocs.status import SafetyStatus
from cbfdocs.viz.encoding import decode_texts, dequantise, encode_texts, quantise
from cbfdocs.viz.explorer import (
    DATA_SRC_PLACEHOLDER,
    Explorer,
    ReadoutRecorder,
    active_rows,
    choice,
    config_choice,
    goal_picker,
    numeric,
    record,
)
from cbfdocs.viz.scene import SceneRenderer, scene_from_trajectory
from cbfdocs.viz.style import COMPARISON_COLORS, SCENE_STYLE

# -- encodings --------------------------------------------------------------------------------


@given(
    st.lists(
        st.floats(min_value=-1e4, max_value=1e4, allow_nan=False, allow_infinity=False),
        min_size=1,
        max_size=200,
    )
)
def test_quantised_values_are_within_half_a_step(values):
    packed = quantise(values)
    decoded = dequantise(packed)
    assert decoded.shape == (len(values),)
    np.testing.assert_allclose(decoded, values, rtol=0, atol=packed["s"] / 2 + 1e-12)
    span = max(values) - min(values)
    assert packed["s"] <= max(span / 60000, 1.0)


def test_quantise_keeps_non_finite_values():
    decoded = dequantise(quantise([0.0, np.nan, np.inf, -np.inf, 2.0]))
    assert np.isnan(decoded[1]) and decoded[2] == np.inf and decoded[3] == -np.inf
    np.testing.assert_allclose(decoded[[0, 4]], [0.0, 2.0], atol=1e-4)


def test_quantise_is_strict_json():
    json.dumps(quantise([np.nan, 1.0, np.inf]), allow_nan=False)


_FORMATS = st.sampled_from(["{:+.3f} m²", "{:.3f} m/s", "{:d}", "{:.2f} / {:.2f} m/s"])


@given(
    st.lists(
        st.tuples(_FORMATS, st.floats(-50, 50), st.floats(0, 5), st.integers(0, 40)),
        min_size=1,
        max_size=40,
    )
)
def test_readout_texts_round_trip(rows):
    texts = []
    for fmt, a, b, n in rows:
        if fmt == "{:d}":
            texts.append(fmt.format(n))
        elif "/" in fmt:
            texts.append(fmt.format(b, a))
        else:
            texts.append(fmt.format(a))
    assert decode_texts(encode_texts(texts)) == texts


def test_readout_texts_keep_words_signed_zeros_and_leading_zeros():
    texts = ["nominal (filter inactive)", "-0.000 m²", "+inf m²", "x 007", "1e-05 s", "+0.000"]
    packed = encode_texts(texts)
    assert decode_texts(packed) == texts
    # a number costs two bytes a frame, not its text
    numeric_rows = [f"{v:+.3f} m²" for v in np.linspace(-1, 1, 300)]
    packed = encode_texts(numeric_rows)
    assert len(packed["t"]) <= 2 and packed["w"] == 2
    assert len(base64.b64decode(packed["v"])) == 2 * 300


# -- recording --------------------------------------------------------------------------------


def test_recorder_keeps_one_readout_row_per_trajectory_row():
    robot = PointRobot()
    recorder = ReadoutRecorder(robot)
    traj = simulate(recorder, 40)
    assert len(recorder.readouts) == len(traj)
    assert list(recorder.readouts[0]) == list(robot.readouts())
    robot.reset()
    for k in range(5):
        robot.step()
        assert recorder.readouts[k] != {} and isinstance(recorder.readouts[k]["status"], str)
    # the k-th row shows what the window showed after step k
    again = PointRobot()
    for _ in range(10):
        again.step()
    assert recorder.readouts[9] == again.readouts()
    assert recorder.readouts[-1] == recorder.readouts[-2]


def test_active_rows_cut_the_idle_tail():
    robot = PointRobot()
    traj = simulate(robot, 600)
    kept = active_rows(traj, robot.config.goal_tol, linger=0.5)
    reached = float(robot.metrics(traj)["time_to_goal"])
    assert kept < len(traj)
    assert traj.t[kept - 1] == pytest.approx(reached + 0.5, abs=1e-9)
    stuck = PointRobot(
        PointRobotConfig(
            start=(-3.0, 0.0), goal=(3.0, 0.0), obstacles=((0.0, 0.0, 1.0),), deadlock=False
        )
    )
    traj = simulate(stuck, 600)
    kept = active_rows(traj, 0.05, linger=0.5)
    assert kept < len(traj)
    moved = np.linalg.norm(np.diff(traj.x[kept - 1 :], axis=0), axis=1)
    assert moved.max() <= 1e-4  # nothing happens in what was cut


# -- the grid of runs -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def small_explorer():
    return Explorer.from_grid(
        "point-robot",
        [
            numeric("alpha", [0.5, 4.0], default=0.5),
            numeric("r_safe", [0.1, 0.4], default=0.1),
            goal_picker([(4.5, 0.2), (4.5, 1.8)]),
        ],
        steps=200,
        max_frames=80,
    )


def test_every_combination_is_run_with_its_options(small_explorer):
    ex = small_explorer
    assert set(ex.runs) == {(a, r, g) for a in range(2) for r in range(2) for g in range(2)}
    obstacles = ex.runs[(0, 1, 0)].trajectory.obstacles[0]
    np.testing.assert_allclose(obstacles[:, 3] - obstacles[:, 2], 0.4)
    goal = ex.runs[(1, 0, 1)].trajectory.goal[0]
    np.testing.assert_allclose(goal, (4.5, 1.8))
    slow, fast = (ex.runs[(a, 0, 0)].trajectory for a in (0, 1))
    assert not np.allclose(slow.x[:50], fast.x[:50])


def test_payload_decodes_to_the_runs(small_explorer):
    ex = small_explorer
    payload = json.loads(json.dumps(ex.payload(), allow_nan=False))
    assert payload["readouts"] == list(PointRobot().readouts())
    assert [p["default"] for p in payload["parameters"]] == [0, 0, 0]
    run = payload["runs"]["1,1,1"]
    recorded = ex.runs[(1, 1, 1)]
    t = dequantise(run["t"])
    rows = np.searchsorted(recorded.trajectory.t, t - 1e-6)
    assert run["frames"] == len(t) <= 80
    pos = dequantise(run["pos"]).reshape(len(t), 1, 2)
    np.testing.assert_allclose(pos[:, 0], recorded.trajectory.x[rows], atol=1e-3)
    status = np.frombuffer(base64.b64decode(run["status"]), dtype=np.uint8)
    np.testing.assert_array_equal(status, recorded.trajectory.status[rows])
    for r, name in enumerate(payload["readouts"]):
        texts = decode_texts(run["readouts"][r])
        assert texts == [recorded.readouts[int(k)][name] for k in rows]
    series = dequantise(run["series"]["min_h"])
    np.testing.assert_allclose(series, recorded.trajectory.min_h[rows], atol=1e-3)
    obstacles = np.asarray(run["obstacles"])
    np.testing.assert_allclose(obstacles, recorded.trajectory.obstacles[0], atol=1e-4)


def test_payload_style_is_the_scene_style(small_explorer):
    style = small_explorer.payload()["style"]
    assert [s["color"] for s in style["status"]] == [s.color for s in SafetyStatus]
    assert style["layers"]["obstacle"]["color"] == SCENE_STYLE["obstacle"].color
    assert style["robot_radius"] == SCENE_STYLE.robot_radius


def test_panels_share_one_axis_over_the_runs(small_explorer):
    limits = small_explorer.panel_limits()
    assert len(limits) == len(small_explorer.panels)
    low, high = limits[0]
    for combo in small_explorer.runs:
        values = small_explorer.run_series(combo)["min_h"]
        assert low <= values.min() and values.max() <= high
    assert low <= 0 <= high  # min h has its safety line


def test_publish_writes_fragment_and_data(small_explorer, tmp_path):
    fragment = small_explorer.publish(tmp_path)
    text = fragment.read_text()
    assert DATA_SRC_PLACEHOLDER in text and 'class="cbfdocs-explorer"' in text
    data = (tmp_path / "point-robot.js").read_text()
    assert data.startswith("window.cbfdocsExplorerData")
    body = data.splitlines()[1].split(" = ", 1)[1].rstrip(";")
    assert json.loads(body)["name"] == "point-robot"
    assert "cdn" not in text.lower() and "https://" not in text


def test_save_writes_one_self_contained_page(small_explorer, tmp_path):
    page = small_explorer.save(tmp_path / "explorer.html").read_text()
    assert "window.cbfdocsExplorer =" in page  # the script is inline
    assert "window.cbfdocsExplorerData" in page  # and so is the data
    assert "<script src=" not in page


def test_parameter_helpers_check_their_input():
    with pytest.raises(ValueError, match="default"):
        numeric("alpha", [1.0, 2.0], default=3.0)
    with pytest.raises(ValueError, match="no choice field"):
        config_choice(RiseObserverConfig, "alpha")
    words = config_choice(RiseObserverConfig, "filter")
    assert [o.overrides["filter"] for o in words.options] == list(
        next(
            f.metadata["choices"]
            for f in __import__("dataclasses").fields(RiseObserverConfig)
            if f.name == "filter"
        )
    )
    both = numeric(("alpha1", "alpha2"), [1.0, 2.0])
    assert both.options[1].overrides == {"alpha1": 2.0, "alpha2": 2.0}
    preset = choice("disturbance", {"wind": {}, "gust": {"gust": True}}, default="gust")
    assert preset.default == 1 and preset.kind == "choice"
    with pytest.raises(ValueError, match="no run"):
        Explorer("x", "x", [numeric("alpha", [1.0, 2.0])], {}, panels=[], series=dict)


def test_demo_3_overlay_layers_follow_the_field():
    from cbfdocs.viz.fields import explorer_overlay

    ex = Explorer.from_grid(
        "rise-observer",
        [choice("disturbance", {"wind": {}, "gust": {"gust": True}})],
        overlay=explorer_overlay(spacing=2.0),
        steps=60,
    )
    assert ex.overlay_layers == ["field", "estimate"]
    payload = ex.payload()
    wind = {layer["layer"]: layer for layer in payload["runs"]["0"]["overlays"]}
    gust = {layer["layer"]: layer for layer in payload["runs"]["1"]["overlays"]}
    assert wind["field"].get("static") is True  # a constant wind is stored once
    assert not gust["field"].get("static")
    field = ex.runs[(1,)].overlays[0]
    assert field.vectors.shape[0] == len(ex.runs[(1,)].trajectory)


# -- one style for the renderer and the explorer ----------------------------------------------


def test_renderer_draws_with_the_scene_style():
    fig, ax = plt.subplots()
    try:
        renderer = SceneRenderer(ax, (-5, 5), (-3, 3))
        renderer.update(scene_from_trajectory(simulate(PointRobot(), 5), 3))
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        for name in ("obstacle", "margin", "trail", "nominal", "filtered", "goal"):
            assert SCENE_STYLE[name].label in labels
        face = renderer._obstacles.get_facecolor()[0]
        np.testing.assert_allclose(
            face[:3], plt.matplotlib.colors.to_rgb(SCENE_STYLE["obstacle"].color)
        )
    finally:
        plt.close(fig)


def test_obstacles_and_comparisons_avoid_the_status_colours():
    status = {s.color.lower() for s in SafetyStatus}
    assert SCENE_STYLE["obstacle"].color.lower() not in status
    assert SCENE_STYLE["margin"].color.lower() not in status
    assert not status & {c.lower() for c in COMPARISON_COLORS}


def test_record_uses_the_runner():
    calls = []

    def runner(scenario, steps):
        calls.append(steps)
        return simulate(scenario, steps)

    run = record(PointRobot(), 7, runner)
    assert calls == [7] and len(run.readouts) == len(run.trajectory) == 8


def test_frames_hold_a_list_of_robots():
    """N robots per frame (multi-agent demos): positions, inputs, goals, status per robot."""
    from cbfdocs.scenarios.multi_agent import MultiAgentConfig, MultiAgentScenario
    from cbfdocs.viz.explorer import Panel, RecordedRun

    robots = 3
    traj = simulate(MultiAgentScenario(MultiAgentConfig(n=robots)), 29)
    rows, x = len(traj), traj.x
    assert traj.agent_status is not None and x.shape == (rows, robots, 2)
    run = RecordedRun(traj, [{"agents": f"{robots} robots"}] * rows)
    ex = Explorer(
        "swarm",
        "three robots",
        [numeric("alpha", [1.0])],
        {(0,): run},
        panels=[Panel("min h (m²)", ())],
        series=lambda traj: {},
    )
    payload = ex.payload()["runs"]["0"]
    assert payload["robots"] == robots
    pos = dequantise(payload["pos"]).reshape(payload["frames"], robots, 2)
    np.testing.assert_allclose(pos, x[: payload["frames"]], atol=1e-3)
    status = np.frombuffer(base64.b64decode(payload["status"]), dtype=np.uint8)
    assert status.size == payload["frames"] * robots
    frames = payload["frames"]
    np.testing.assert_array_equal(status.reshape(frames, robots), traj.agent_status[:frames])
    assert np.asarray(payload["goal"]).shape == (robots, 2)


# -- regions and the overlays of demos 4-6 ----------------------------------------------------


def test_corridor_regions_cover_the_wall_band_and_leave_the_gates_open():
    from cbfdocs.scenarios.or_corridor import OrCorridor, OrCorridorConfig
    from cbfdocs.viz.corridor import WORLD, corridor_regions

    config = OrCorridorConfig()
    robot = OrCorridor(config)
    traj = simulate(robot, 5)
    wall, gates = corridor_regions(robot, traj)
    assert (wall.name, gates.name) == ("wall", "gate")
    x_w, eps = traj.extras["wall"][0]
    for rects in (wall.rects, gates.rects):
        np.testing.assert_allclose(rects[:, [0, 2]], [[x_w - eps, x_w + eps]] * len(rects))
    covered = np.sum(wall.rects[:, 3] - wall.rects[:, 1]) + np.sum(
        gates.rects[:, 3] - gates.rects[:, 1]
    )
    assert covered == pytest.approx(WORLD[1][1] - WORLD[1][0])  # the whole band, once
    for y, w in traj.extras["gates"][0]:  # no solid block inside a gate's opening
        inside = (wall.rects[:, 1] < y + w / 2 - 1e-9) & (wall.rects[:, 3] > y - w / 2 + 1e-9)
        assert not inside.any()


def test_regions_travel_in_the_payload_with_their_style():
    from cbfdocs.viz.corridor import corridor_regions

    ex = Explorer.from_grid(
        "or-corridor", [choice("filter", {"mcbf": {}})], steps=5, overlay=corridor_regions
    )
    assert ex.region_layers == ["wall", "gate"]
    regions = ex.payload()["runs"]["0"]["regions"]
    assert [r["layer"] for r in regions] == ["wall", "gate"]
    np.testing.assert_allclose(regions[0]["rects"], ex.runs[(0,)].regions[0].rects, atol=1e-4)
    assert "wall" in ex.payload()["style"]["layers"]


def test_a_recorded_pen_becomes_a_region():
    ex = Explorer.from_grid(
        "multi-agent", [choice("layout", {"pen": {"scenario": "shepherding"}})], steps=3
    )
    pen = ex.runs[(0,)].regions
    assert [r.name for r in pen] == ["pen"]
    traj = ex.runs[(0,)].trajectory
    np.testing.assert_allclose(pen[0].rects, traj.extras["regions"][0].reshape(-1, 4))
    swap = Explorer.from_grid("multi-agent", [choice("layout", {"swap": {}})], steps=3)
    assert swap.runs[(0,)].regions == []  # no pen, no region


def test_drift_layers_show_the_true_and_the_learned_drift():
    from cbfdocs.scenarios.adaptive_dnn import AdaptiveDNNConfig, AdaptiveDNNScenario
    from cbfdocs.viz.drift import drift_layers

    robot = AdaptiveDNNScenario(AdaptiveDNNConfig())
    traj = simulate(robot, 4)
    true, learned = drift_layers(robot, traj, every=3)
    assert (true.name, learned.name) == ("drift", "learned")
    np.testing.assert_allclose(true.points, robot.grid[::3])
    np.testing.assert_allclose(true.vectors, traj.extras["f_grid"][:, ::3])
    np.testing.assert_allclose(learned.vectors, traj.extras["phi_grid"][:, ::3])
    assert not np.allclose(learned.vectors[0], learned.vectors[-1])  # it learns


def test_demo_panels_of_demos_5_and_6_follow_their_runs():
    from cbfdocs.scenarios.multi_agent import MultiAgentConfig, MultiAgentScenario
    from cbfdocs.scenarios.or_corridor import OrCorridor, OrCorridorConfig, input_jumps
    from cbfdocs.viz.explorer_panels import demo_panels

    _, series = demo_panels("multi-agent")
    config = MultiAgentConfig(n=4)
    traj = simulate(MultiAgentScenario(config), 10)
    values = series(traj)
    np.testing.assert_allclose(values["d_safe"], config.d_safe)
    np.testing.assert_allclose(values["min_distance"], traj.extras["min_distance"])
    _, series = demo_panels("or-corridor")
    traj = simulate(OrCorridor(OrCorridorConfig()), 30)
    values = series(traj)
    np.testing.assert_allclose(values["jump"][1:-1], input_jumps(traj))
    np.testing.assert_allclose(values["lambda_max"], traj.h[:, 0])


def test_agents_carry_their_safety_disc_and_the_legend_follows_the_runs():
    from cbfdocs.scenarios.multi_agent import MultiAgentConfig
    from cbfdocs.viz.explorer_bokeh import legend_html

    swarm = Explorer.from_grid("multi-agent", [choice("layout", {"swap": {}})], steps=3)
    assert swarm.payload()["runs"]["0"]["agent_radius"] == MultiAgentConfig().d_safe / 2
    assert swarm.has_agent_discs and not swarm.has_obstacles
    legend = legend_html(swarm)
    assert "safety disc of an agent" in legend and SCENE_STYLE["obstacle"].label not in legend
    robot = Explorer.from_grid("point-robot", [choice("a", {"one": {}})], steps=3)
    assert "agent_radius" not in robot.payload()["runs"]["0"]
    assert SCENE_STYLE["obstacle"].label in legend_html(robot)


# -- words on the page, the network of demo 7, the dogs of demo 8, per-run views --------------


def test_config_choice_labels_buttons_in_words():
    from cbfdocs.scenarios.double_integrator import DoubleIntegratorConfig

    param = config_choice(
        DoubleIntegratorConfig, "limits", labels={"qp": "inside the QP", "clip": "clipped"}
    )
    assert [o.label for o in param.options] == ["inside the QP", "clipped"]
    assert [dict(o.overrides) for o in param.options] == [{"limits": "qp"}, {"limits": "clip"}]
    assert param.options[param.default].overrides == {"limits": DoubleIntegratorConfig().limits}
    partly = config_choice(DoubleIntegratorConfig, "limits", labels={"qp": "inside the QP"})
    assert [o.label for o in partly.options] == ["inside the QP", "clip"]
    with pytest.raises(ValueError, match="same button"):
        config_choice(DoubleIntegratorConfig, "limits", labels={"qp": "x", "clip": "x"})


@pytest.mark.parametrize(
    ("name", "label"),
    [
        ("lambda_2", "λ₂"),
        ("lambda_3", "λ₃"),
        ("Min Distance", "min distance"),
        ("QP status", "QP status"),
        ("to P", "to P"),
        ("edges", "edges"),
    ],
)
def test_readout_labels_are_spelled_as_on_the_page(name, label):
    from cbfdocs.viz.explorer import readout_label

    assert readout_label(name) == label


def test_connectivity_explorer_carries_the_network():
    from cbfdocs.connectivity import edge_weights
    from cbfdocs.scenarios.connectivity import ONG2025_PRESET
    from cbfdocs.viz.explorer_bokeh import legend_html
    from cbfdocs.viz.network import EDGE_COLOR, explorer_network

    ex = Explorer.from_grid(
        "connectivity",
        [choice("c", {"one": {}})],
        base=ONG2025_PRESET,
        steps=5,
        overlay=explorer_network,
    )
    run = ex.runs[(0,)]
    graph = run.graph
    assert graph is not None and graph.color == EDGE_COLOR and graph.centre == 0
    traj = run.trajectory
    weights, _ = edge_weights(traj.x[3], ONG2025_PRESET["R"])
    i, j = graph.pairs.T
    np.testing.assert_allclose(graph.weights[3] * (np.e - 1), weights[i, j], atol=1e-12)
    assert (graph.weights[3] > 0).sum() == (np.triu(weights, 1) > 0).sum() > 0
    assert run.marks is not None and run.marks.indices == (0,)
    payload = ex.payload()["runs"]["0"]
    assert payload["graph"]["pairs"] == graph.pairs.tolist()
    shares = dequantise(payload["graph"]["w"]).reshape(payload["frames"], -1)
    np.testing.assert_allclose(shares, graph.weights[: payload["frames"]], atol=1e-3)
    np.testing.assert_allclose(dequantise(payload["graph"]["radius"]), ONG2025_PRESET["R"])
    assert payload["marks"]["indices"] == [0]
    legend = legend_html(ex)
    assert "leader" in legend and "communication edge" in legend and "range R" in legend


def test_herding_explorer_marks_the_dogs():
    from cbfdocs.viz.explorer_bokeh import legend_html
    from cbfdocs.viz.herding import SHEEP_SCALE, explorer_herd

    ex = Explorer.from_grid(
        "herding",
        [numeric("n_dogs", [1, 2], default=2), numeric("n_sheep", [4])],
        steps=3,
        overlay=explorer_herd,
    )
    for combo, dogs in (((0, 0), 1), ((1, 0), 2)):
        marks = ex.runs[combo].marks
        assert marks is not None and marks.indices == tuple(range(dogs))
        assert marks.others_scale == SHEEP_SCALE < 1
    legend = legend_html(ex)
    assert "dog (dark rim)" in legend and "sheep" in legend


def test_multi_agent_runs_each_fill_the_scene_and_single_robots_keep_one_view():
    swarm = Explorer.from_grid(
        "multi-agent",
        [
            choice(
                "layout", {"swap": {"scenario": "circle-swap"}, "pen": {"scenario": "shepherding"}}
            )
        ],
        steps=3,
    )
    assert not swarm.fixed_view
    (sx0, sx1), (sy0, sy1) = swarm.run_view((0,))
    (gx0, gx1), (gy0, gy1) = swarm.view
    assert (sx1 - sx0) < 0.8 * (gx1 - gx0), "the swap is shown in the corner of the pen"
    aspect = (gy1 - gy0) / (gx1 - gx0)
    assert (sy1 - sy0) / (sx1 - sx0) == pytest.approx(aspect)
    pos = swarm.runs[(0,)].trajectory.x[..., :2].reshape(-1, 2)
    assert sx0 <= pos[:, 0].min() and pos[:, 0].max() <= sx1
    assert sy0 <= pos[:, 1].min() and pos[:, 1].max() <= sy1
    views = {key: run["view"] for key, run in swarm.payload()["runs"].items()}
    assert views["0"] != views["1"]
    robot = Explorer.from_grid("point-robot", [numeric("alpha", [0.5, 2.0])], steps=3)
    assert robot.fixed_view and "view" not in robot.payload()["runs"]["0"]


def test_caption_is_shown_under_the_title(small_explorer):
    from cbfdocs.viz.explorer_bokeh import build_document

    small_explorer.caption = "Watch the <orange> arrow."
    script, _ = build_document(small_explorer)
    # the Div's HTML, escaped once more inside the embedding script
    assert "cbfdocs-caption" in script and "Watch the &amp;lt;orange&amp;gt; arrow." in script
    assert "<orange>" not in script

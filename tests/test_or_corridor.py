"""Demo 6, the OR corridor: safety over random layouts, continuity, c_perp, the four filters,
the eigen-step's failure, the CLI report and bad input, and the window."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from layouts import random_point
from windows import mouse, open_window

from cbfdocs.barriers import WallWithGates, softmax_union, softmax_union_value
from cbfdocs.cli import main
from cbfdocs.errors import InvalidParameterError
from cbfdocs.scenarios import DEMOS
from cbfdocs.scenarios.or_corridor import (
    FILTERS,
    OrCorridor,
    OrCorridorConfig,
    crossings,
    input_jumps,
    multiplicity_instants,
)
from cbfdocs.sim import simulate
from cbfdocs.status import SafetyStatus


def run(steps: int = 300, **settings):
    robot = OrCorridor(OrCorridorConfig(**settings))
    traj = simulate(robot, steps)
    return robot, traj, robot.metrics(traj)


def random_gates(rng: np.random.Generator) -> tuple[tuple[float, float], ...]:
    """One to four gates with widths in [0.4, 1.0] m that do not overlap."""
    count = int(rng.integers(1, 5))
    while True:
        widths = rng.uniform(0.4, 1.0, count)
        centres = np.sort(rng.uniform(-2.5, 2.5, count))
        if np.all(np.diff(centres) >= (widths[1:] + widths[:-1]) / 2):
            return tuple((float(y), float(w)) for y, w in zip(centres, widths, strict=True))


def random_case(rng: np.random.Generator) -> dict:
    """A random layout and start on either side, goal usually across, in the sliders' ranges."""
    side = float(rng.choice([-1.0, 1.0]))
    start = random_point(rng, (0.5, 4.5), (-2.8, 2.8))
    goal = random_point(rng, (0.5, 4.5), (-2.8, 2.8))
    across = rng.random() < 0.85
    return {
        "start": (side * start[0], start[1]),
        "goal": ((-side if across else side) * goal[0], goal[1]),
        "gates": random_gates(rng),
        "eps": float(rng.uniform(0.1, 0.45)),
        "alpha": float(rng.uniform(0.3, 8.0)),
        "c_perp": float(rng.choice([0.0, rng.uniform(0.0, 10.0)])),
        "u_max": float(rng.uniform(0.3, 2.0)),
        "nominal": str(rng.choice(["gate-plan", "straight"])),
    }


# --------------------------------------------------------------------------------- safety


def test_the_default_run_crosses_the_middle_gate_safely() -> None:
    robot, traj, m = run()
    assert m["violations"] == 0 and m["min_lambda_max"] > 0
    assert m["reached_goal"] and m["gate_used"] == 2 and m["crossings"] == 1
    assert m["planned_gate"] == 2 and m["lmi_violations"] == 0
    assert len(m["multiplicity_instants"]) == 2  # into the gate and out of it
    assert np.all(np.abs(traj.u) <= robot.config.u_max + 1e-12)  # the box is in the QP


def test_zero_violations_over_random_layouts_with_the_mcbf_filter() -> None:
    """At least 100 seeded random starts, goals and gate layouts inside the hypotheses of the
    sampled-data proposition: lambda_max(H) never goes below zero."""
    rng = np.random.default_rng(20260611)
    covered, crossed, worst = 0, 0, np.inf
    while covered < 110:
        case = random_case(rng)
        try:
            robot = OrCorridor(OrCorridorConfig(**case))
        except InvalidParameterError:  # a start inside the keep-out band: draw again
            continue
        if not robot.sampled_guarantee():
            continue
        traj = simulate(robot, 240)
        m = robot.metrics(traj)
        assert m["violations"] == 0, case
        assert m["infeasible_steps"] == 0, case
        assert np.all(np.abs(traj.u) <= robot.config.u_max * (1 + 1e-12)), case
        worst = min(worst, m["min_lambda_max"])
        covered += 1
        crossed += m["crossings"] > 0
    assert worst >= -robot.corridor.violation_tolerance()
    assert crossed >= 50  # the cases do go through gates, not only stay away from the wall


def test_the_hypothesis_alpha_dt_at_most_one_matters() -> None:
    """Straight into the wall: with alpha dt = 1.6 the sampled loop overshoots into the band,
    with alpha dt = 0.5 it does not (and the report says which case the proposition covers)."""
    layout = {"start": (-3.0, 0.9), "goal": (3.0, 0.9), "nominal": "straight", "dt": 0.2}
    _, _, bad = run(100, **layout, alpha=8.0)
    _, _, good = run(100, **layout, alpha=2.5)
    assert bad["violations"] > 0 and not bad["sampled_guarantee"]
    assert good["violations"] == 0


def test_a_straight_nominal_stalls_at_the_wall_under_every_filter() -> None:
    """Start and goal level with no gate: no filter guides the robot to a gate. Each stops at
    its own boundary: lambda_max -> 0 for the exact filters, log(p)/kappa for soft-max."""
    layout = {"start": (-4.0, 0.9), "goal": (4.0, 0.9), "nominal": "straight"}
    for name in FILTERS:
        robot, traj, m = run(**layout, filter=name)
        assert m["crossings"] == 0 and not m["reached_goal"] and m["violations"] == 0
        final = traj.h[-1, 0]
        limit = np.log(len(robot.corridor)) / robot.config.kappa if name == "softmax" else 0.0
        assert final == pytest.approx(limit, abs=1e-3), name
        if name != "softmax":  # at the keep-out band's edge, |x - x_w| = eps
            assert traj.x[-1, 0] == pytest.approx(-robot.config.eps, abs=1e-4)
    _, _, planned = run(**{**layout, "nominal": "gate-plan"})
    assert planned["reached_goal"] and planned["gate_used"] == 3 and planned["violations"] == 0


def test_the_gate_plan_is_continuous_in_the_state() -> None:
    """The nominal input changes by O(dt) per step: every jump of the MCBF input is the
    filter's, not the plan's."""
    robot = OrCorridor()
    rng = np.random.default_rng(1)
    for _ in range(300):
        x = np.array(random_point(rng, (-4.5, 4.5), (-2.8, 2.8)))
        step = 1e-6 * rng.normal(size=2)
        change = np.linalg.norm(robot.nominal(x + step) - robot.nominal(x))
        assert change <= 1e-4 * (1.0 + robot.config.u_max / robot.config.eps)
    _, traj, _ = run()
    nominal_jumps = np.linalg.norm(np.diff(traj.u_nom[:-1], axis=0), axis=1)
    assert nominal_jumps.max() < 0.05


def test_two_way_crossing_and_the_gate_used() -> None:
    robot = OrCorridor()
    first = simulate(robot, 260)
    assert crossings(first)[-1][1] == 2
    robot.set_goal((-4.0, 2.2))  # back across, from the right
    assert robot.plan == 2  # 0-based: gate 3 is on the shortest way back
    back = simulate(robot, 300, reset=False)
    m = robot.metrics(back)
    assert m["gate_used"] == 3 and m["reached_goal"] and m["violations"] == 0


# ------------------------------------------------------------------ continuity, c_perp


def test_mcbf_input_jumps_shrink_with_dt_and_scalar_max_jumps_do_not() -> None:
    jumps = {name: [] for name in ("mcbf", "scalar-max")}
    for dt in (0.05, 0.025, 0.0125):
        for name in jumps:
            _, _, m = run(round(7 / dt), dt=dt, filter=name)
            jumps[name].append(m["max_jump_near_multiplicity"])
    mcbf, scalar = np.array(jumps["mcbf"]), np.array(jumps["scalar-max"])
    assert np.all(mcbf[1:] / mcbf[:-1] < 0.6)  # about halves with dt: continuous
    assert np.all(scalar > 0.5) and scalar[-1] >= 0.95 * scalar[0]  # a jump of the limit
    assert mcbf[-1] < 0.02


def test_larger_c_perp_lets_the_robot_slide_along_the_wall_and_switch_faster() -> None:
    """Near the wall outside a gate, the gate rows bound the sliding speed by
    alpha lambda_max + c_perp (lambda_max - h_i): with c_perp = 0 the robot freezes as it
    reaches the wall, larger values let it slide sooner to the gate, at the price of faster
    input changes when the largest component changes."""
    layout = {"start": (-3.0, 0.9), "goal": (3.0, 0.0), "nominal": "straight"}
    times, near_jumps = [], []
    for c_perp in (0.1, 1.0, 10.0):
        _, _, m = run(600, **layout, c_perp=c_perp)
        assert m["reached_goal"] and m["violations"] == 0
        times.append(m["time_to_goal"])
        near_jumps.append(m["max_jump_near_multiplicity"])
    assert times[0] > times[1] > times[2]
    assert near_jumps[0] < near_jumps[1] < near_jumps[2]
    _, traj, frozen = run(600, **layout, c_perp=0.0)
    assert not frozen["reached_goal"] and frozen["crossings"] == 0
    # stuck against the wall outside the gate's band: lambda_max -> 0 and the input -> 0
    assert traj.h[-1, 0] < 1e-3 and np.abs(traj.u[-2]).max() < 1e-3
    assert abs(traj.x[-1, 1]) > 0.35


def test_multiplicity_instants_are_where_the_largest_component_changes() -> None:
    _, traj, _ = run()
    comps = traj.extras["components"]
    instants = multiplicity_instants(traj)
    for t in instants:
        k = int(np.searchsorted(traj.t, t)) - 1
        top_two = np.sort(comps[k])[-2:]
        assert top_two[1] - top_two[0] < 0.05  # nearly tied just before the instant
    assert len(input_jumps(traj)) == len(traj) - 2


# -------------------------------------------------------------------- the other filters


def test_smooth_components_describe_the_nonsmooth_or_of_the_original() -> None:
    """max_i h_i >= 0 exactly where some max(|x - x_w| - eps, w_i/2 - |y - y_i|) >= 0."""
    corridor = WallWithGates(0.3, 0.25, [(-1.7, 0.9), (0.0, 0.7), (1.6, 0.5)])
    rng = np.random.default_rng(8)
    points = rng.uniform([-1.0, -3.0], [1.6, 3.0], (20000, 2))
    smooth = corridor.value(points).max(axis=1) >= 0
    away = np.abs(points[:, 0] - 0.3) - 0.25
    level = corridor.gates[:, 1] / 2 - np.abs(points[:, 1:2] - corridor.gates[:, 0])
    nonsmooth = np.maximum(away[:, None], level).max(axis=1) >= 0
    np.testing.assert_array_equal(smooth, nonsmooth)
    assert 0.05 < np.mean(~smooth) < 0.5  # both kinds of points are drawn


def test_softmax_safe_set_lies_inside_the_exact_set() -> None:
    corridor = WallWithGates(0.0, 0.3, [(-1.7, 0.9), (0.0, 0.7), (1.7, 0.9)])
    rng = np.random.default_rng(3)
    points = rng.uniform([-1.0, -3.0], [1.0, 3.0], (5000, 2))
    h = corridor.value(points)
    for kappa in (5.0, 30.0, 300.0):
        soft = softmax_union_value(h, kappa)
        exact = h.max(axis=1)
        assert np.all(soft <= exact + 1e-12)
        assert np.all(soft >= exact - np.log(h.shape[1]) / kappa - 1e-12)
        assert not np.any((soft >= 0) & (exact < 0))
        value, grad = softmax_union(h[0], corridor.gradient(points[0]), kappa)
        assert value == pytest.approx(float(soft[0]))
        step = 1e-7 * np.array([1.0, 0.0])
        fd = (softmax_union_value(corridor.value(points[0] + step), kappa) - soft[0]) / 1e-7
        assert grad[0] == pytest.approx(float(fd), rel=1e-4, abs=1e-6)


def test_a_narrow_gate_is_closed_for_the_softmax_filter() -> None:
    """log(p)/kappa > (w/2)^2: the soft-max set has no passage, the exact set has one."""
    layout = {"gates": ((0.0, 0.3),), "start": (-3.0, 0.0), "goal": (3.0, 0.0)}
    _, _, soft = run(**layout, filter="softmax", kappa=10.0)
    _, _, exact = run(**layout, filter="mcbf")
    assert soft["crossings"] == 0 and exact["crossings"] == 1


EIGENSTEP_CASE = {
    "start": (-0.9, 0.0),
    "goal": (1.5, 4.3),
    "gates": ((0.0, 0.7),),
    "nominal": "straight",
    "c_perp": 0.05,
}


def test_the_eigenstep_breaks_safety_where_the_mcbf_filter_does_not() -> None:
    """Approaching the wall just above the gate, the nominal input violates the wall row (the
    largest component's) and the gate row (barely loosened by a small c_perp); the eigen-step
    repairs the worse one, the gate row, and the robot enters the keep-out band."""
    _, traj, step = run(150, **EIGENSTEP_CASE, filter="eigen-step")
    _, _, exact = run(150, **EIGENSTEP_CASE, filter="mcbf")
    assert step["lmi_violations"] > 0 and step["violations"] > 0
    assert step["min_lambda_max"] < -0.05
    assert np.any(traj.status == SafetyStatus.VIOLATED)
    assert exact["violations"] == 0 and exact["lmi_violations"] == 0


def test_the_sdp_path_gives_the_same_run_as_the_diagonal_path() -> None:
    _, rows, _ = run(260)
    _, sdp, m = run(260, lmi_solver="sdp")
    np.testing.assert_allclose(sdp.u, rows.u, atol=1e-6)
    np.testing.assert_allclose(sdp.x, rows.x, atol=1e-6)
    assert m["violations"] == 0


def test_infeasible_after_a_gate_is_dragged_away_is_a_stop() -> None:
    """Dragging the gate off the robot inside the wall leaves it outside the safe set. If the
    box allows the way back, the filter takes it; if not, the problem is infeasible: a status
    and an emergency stop, never an error."""
    for u_max, alpha, recovers in ((1.0, 1.0, True), (0.2, 10.0, False)):
        config = OrCorridorConfig(start=(-0.1, 0.0), goal=(3.0, 0.0), alpha=alpha, u_max=u_max)
        robot = OrCorridor(config)
        robot.move_obstacle(1, (0.0, 2.5))  # the middle gate, up until it meets gate 3
        assert robot.corridor.gates[1, 0] == pytest.approx(0.9)
        traj = simulate(robot, 40, reset=False)
        assert SafetyStatus(int(traj.status[0])) is SafetyStatus.VIOLATED
        assert np.all(np.isfinite(traj.x))
        feasible = traj.extras["feasible"][:-1]
        if recovers:
            assert feasible.all() and traj.h[-1, 0] >= 0.0
        else:
            assert not feasible.any() and np.all(traj.u == 0.0)


def test_scenes_carry_the_corridor_live_and_from_a_recorded_run() -> None:
    from cbfdocs.viz.scene import scene_from_trajectory

    robot, traj, _ = run(120)
    live = robot.scene()
    recorded = scene_from_trajectory(traj, len(traj) - 1)
    for scene in (live, recorded):
        np.testing.assert_array_equal(scene.gates, robot.corridor.gates)
        np.testing.assert_array_equal(scene.wall, [robot.config.wall_x, robot.config.eps])
    assert live.largest_component == recorded.largest_component == 0  # past the wall
    k = int(np.argmax(traj.extras["largest"] == 2))
    assert scene_from_trajectory(traj, k).largest_component == 2  # inside the middle gate
    assert scene_from_trajectory(run(5, filter="mcbf")[1], 0).obstacles.shape == (0, 4)


def test_dragged_gates_never_overlap_and_replan() -> None:
    robot = OrCorridor()
    robot.move_obstacle(1, (0.0, 5.0))
    gates = robot.corridor.gates
    assert gates[1, 0] == pytest.approx(gates[2, 0] - (gates[1, 1] + gates[2, 1]) / 2)
    with pytest.raises(InvalidParameterError, match="gate index"):
        robot.move_obstacle(3, (0.0, 0.0))
    with pytest.raises(InvalidParameterError, match="no obstacles to add"):
        robot.add_obstacle((0.0, 0.0), 0.3)


# ------------------------------------------------------------------------- CLI, window


def test_cli_json_report_has_the_corridor_fields(capsys) -> None:
    assert main(["run", "or-corridor", "--json", "--set", "filter=scalar-max"]) == 0
    report = json.loads(capsys.readouterr().out)
    expected = {
        "min_h",
        "violations",
        "infeasible_steps",
        "reached_goal",
        "time_to_goal",
        "max_modification",
        "min_lambda_max",
        "gate_used",
        "max_input_jump",
        "input_total_variation",
        "filter",
    }
    assert expected <= report.keys()
    assert report["filter"] == "scalar-max" and report["gate_used"] == 2
    assert report["min_h"] == report["min_lambda_max"]


def test_cli_set_accepts_every_documented_key(capsys) -> None:
    args = ["run", "or-corridor", "--json", "--steps", "40"]
    for pair in (
        "eps=0.2",
        "c_perp=2",
        "alpha=3",
        "u_max=1.5",
        "gates=-1,0.8;1,0.6",
        "start=-3,-1",
        "goal=3,1",
        "dt=0.025",
        "filter=softmax",
        "nominal=straight",
        "kappa=50",
        "lmi_solver=sdp",
    ):
        args += ["--set", pair]
    assert main(args) == 0
    params = json.loads(capsys.readouterr().out)["params"]
    assert params["gates"] == [[-1.0, 0.8], [1.0, 0.6]] and params["dt"] == 0.025
    assert (params["eps"], params["c_perp"], params["filter"]) == (0.2, 2.0, "softmax")


@pytest.mark.parametrize(
    ("pair", "needle"),
    [
        ("eps=0", "eps=0.0 is out of range: must be > 0"),
        ("eps=-0.3", "eps"),
        ("c_perp=-1", "c_perp=-1.0 is out of range: must be >= 0"),
        ("gates=0,0.8;0.5,0.6", "gates 1 and 2 overlap"),
        ("gates=0,-0.5", "gate widths must be > 0"),
        ("gates=0,1,2", "gates"),
        ("start=-0.1,1", "keep-out band"),
        ("filter=magic", "filter"),
        ("alpha=0", "alpha"),
        ("u_max=-1", "u_max"),
        ("dt=0.5", "dt"),
        ("kappa=0", "kappa"),
    ],
)
def test_cli_bad_input_exits_2_with_one_line(capsys, pair, needle) -> None:
    assert main(["run", "or-corridor", "--set", pair]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.fixture
def window():
    with open_window("or-corridor") as win:
        yield win


def test_window_click_sets_the_goal_on_either_side_and_replans(window) -> None:
    mouse(window, "button_press_event", -4.0, 2.0)  # same side as the robot: no crossing
    np.testing.assert_allclose(window.scenario.goal, [-4.0, 2.0], atol=1e-6)
    assert window.scenario.plan is None
    mouse(window, "button_press_event", 4.0, -1.8)  # across: the plan picks gate 1
    assert window.scenario.plan == 0
    window.advance(5)
    assert "via gate 1" in window.readout_text()


def test_window_drags_a_gate_and_not_the_goal(window) -> None:
    goal = window.scenario.goal.copy()
    mouse(window, "button_press_event", 0.0, 0.1)  # on the middle gate's opening
    mouse(window, "motion_notify_event", 0.1, -0.6)
    mouse(window, "button_release_event", 0.1, -0.6)
    assert window.scenario.corridor.gates[1, 0] == pytest.approx(-0.6)
    np.testing.assert_array_equal(window.scenario.goal, goal)


def test_window_sliders_selector_and_readouts(window) -> None:
    window.advance(5)
    for key, value in (("eps", 0.2), ("c_perp", 4.0), ("alpha", 3.0), ("u_max", 2.0)):
        window.sliders[key].set_val(value)
        assert getattr(window.scenario.config, key) == pytest.approx(value)
    assert window.scenario.corridor.eps == pytest.approx(0.2)
    window.selectors["filter"].set_active(FILTERS.index("softmax"))
    assert window.scenario.config.filter == "softmax"
    window.advance(3)
    text = window.readout_text()
    for label in ("λ_max(H)", "largest component", "Control Modification", "status"):
        assert label in text
    assert "Add obstacle" not in window.buttons  # a wall and gates: nothing to add
    window.add_obstacle()  # called anyway: a message, not an error
    assert "no obstacles to add" in window.message.get_text()


def test_every_selector_offers_valid_choices_of_its_field() -> None:
    for spec in DEMOS.values():
        fields = {f.name: f for f in dataclasses.fields(spec.config_cls)}
        for selector in spec.selectors:
            assert fields[selector.key].metadata["kind"] == "choice"
            assert set(selector.choices) <= set(fields[selector.key].metadata["choices"])

"""`cbfdocs run/list/play adaptive-cruise`: the cruise control preset as a demo of its own."""

from __future__ import annotations

import dataclasses
import gc
import json
import shlex

import matplotlib.pyplot as plt
import numpy as np
import pytest
from windows import mouse, open_window

from cbfdocs.cli import main, run_config
from cbfdocs.interactive import PlayWindow
from cbfdocs.params import describe
from cbfdocs.scenarios import DEMOS
from cbfdocs.scenarios.adaptive_cruise import MIN_GAP, AdaptiveCruise, AdaptiveCruiseConfig
from cbfdocs.sim import simulate
from cbfdocs.status import SafetyStatus

NAME = "adaptive-cruise"
FIELDS = {
    "filter",
    "min_h",
    "violations",
    "infeasible_steps",
    "qp_infeasible_steps",
    "final_approximation_error",
    "min_speed",
    "max_speed",
    "in_operating_range",
    "stopped",
    "duration",
    "command",
    "params",
}


def strict_loads(text: str) -> dict:
    def refuse(constant: str) -> None:
        raise AssertionError(f"non-strict JSON constant {constant}")

    return json.loads(text, parse_constant=refuse)


def run_json(capsys, *args: str) -> dict:
    assert main(["run", NAME, "--json", *args]) == 0
    return strict_loads(capsys.readouterr().out)


def test_default_run_reports_the_fields_and_stops_at_its_duration(capsys):
    report = run_json(capsys)
    config = AdaptiveCruiseConfig()
    assert FIELDS <= report.keys()
    assert report["command"] == "cbfdocs run adaptive-cruise"
    assert report["filter"] == "adaptive" and report["stopped"] == "duration"
    assert report["duration"] == pytest.approx(config.duration, abs=1e-9)
    assert report["violations"] == 0 and report["qp_infeasible_steps"] == 0
    assert report["min_h"] >= 0.0
    assert 0.0 <= report["min_speed"] <= report["max_speed"] <= config.v_max
    assert report["in_operating_range"]
    assert report["final_approximation_error"] < 0.01 * report["initial_approximation_error"]


def test_the_report_is_what_run_config_gives_and_its_command_reproduces_it(capsys):
    fields = {"filter": "oracle", "gamma": 2.0, "headway": 1.2, "duration": 4.0}
    expected = run_config(NAME, AdaptiveCruiseConfig(**fields))
    shown = {k: v for k, v in expected.items() if not k.startswith("_")}
    words = shlex.split(expected["command"])
    assert words[:3] == ["cbfdocs", "run", NAME] and len(words) == 3 + 2 * len(fields)
    assert strict_loads(json.dumps(shown)) == run_json(capsys, *words[3:])
    assert shown["params"]["headway"] == 1.2 and shown["filter"] == "oracle"
    assert len(expected["_trajectory"]) == 81  # 4 s of 0.05 s steps, and the final state


def test_a_run_stops_at_its_duration_or_at_the_step_limit(capsys):
    short = run_json(capsys, "--set", "duration=1", "--steps", "10")
    assert short["stopped"] == "steps" and short["duration"] == pytest.approx(0.5)
    timed = run_json(capsys, "--set", "duration=1")
    assert timed["stopped"] == "duration" and timed["duration"] == pytest.approx(1.0)
    full = run_json(capsys, "--set", "duration=1", "--steps", "30", "--full")
    assert full["duration"] == pytest.approx(1.5)


@pytest.mark.parametrize(
    ("pair", "named", "valid"),
    [
        ("mass=1e-6", "mass", "[100, 100000]"),
        ("brake_fraction=1", "brake_fraction", "(0, 1)"),
        ("barrier=wall", "barrier", "'headway'"),
        ("headway=-1", "headway", "> 0"),
        ("v_lead=-2", "v_lead", ">= 0"),
        ("filter=magic", "filter", "'oracle'"),
        ("hidden=0", "hidden", "[1, 256]"),
        ("hidden=200", "hidden=200, blocks=1", "<= 15000"),
        ("kappa0=0.5", "kappa0", "> gain0"),
        ("k_x=1000", "k_x", ">= 1"),
        ("gamma=30", "gamma * dt", "<= 1"),
        ("duration=0", "duration", "> 0"),
        ("z0=nan", "z0", ""),
        ("wheels=4", "wheels", ""),
    ],
)
def test_bad_input_exits_2_with_one_line_naming_the_parameter(capsys, pair, named, valid):
    assert main(["run", NAME, "--set", pair, "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1
    assert captured.err.startswith("cbfdocs: error: ") and named in captured.err
    assert valid in captured.err and "Traceback" not in captured.err


def test_demo_4_refuses_a_network_whose_gain_matrix_would_not_fit_in_memory(capsys):
    """hidden=256 gave p = 67,074 and a 36 GB Gamma: an allocation traceback, now one line."""
    assert main(["run", "adaptive-dnn", "--set", "hidden=256", "--steps", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "p = 67074" in err and "<= 15000" in err
    from cbfdocs.scenarios.adaptive_dnn import AdaptiveDNNConfig

    assert AdaptiveDNNConfig(hidden=64, blocks=3).shape().n_params == 12802  # the window's


def different_value(row) -> str:
    """A valid non-default value of a configuration field, as the command line writes it."""
    special = {
        "filter": "oracle",
        "barrier": "headway",
        "brake_fraction": "0.7",
        "kappa0": "120",
        "n_sub": "20",
        "dt": "0.04",
        "seed": "3",
    }
    if row.key in special:
        return special[row.key]
    value = float(row.default)
    return str(int(value) + 1) if row.form.startswith("an integer") else repr(value * 1.1 + 0.01)


def test_every_field_can_be_set_from_the_command_line(capsys):
    rows = describe(AdaptiveCruiseConfig)
    assert {row.key for row in rows} == {f.name for f in dataclasses.fields(AdaptiveCruiseConfig)}
    for row in rows:
        text = different_value(row)
        report = run_json(capsys, "--set", f"{row.key}={text}", "--steps", "2")
        shown = report["params"][row.key]
        expected = text if row.key in ("filter", "barrier") else float(text)
        assert shown == expected and report["command"].endswith("--steps 2"), row.key


@pytest.mark.filterwarnings("ignore:Animation was deleted")
def test_save_draws_the_run_on_the_road(tmp_path, capsys):
    out, table = tmp_path / "acc.mp4", tmp_path / "acc.csv"
    args = ["--set", "duration=1", "--save", str(out), "--csv", str(table)]
    assert main(["run", NAME, *args]) == 0
    assert out.stat().st_size > 1000
    rows = table.read_text().splitlines()
    assert rows[0].startswith("t,x0,x1,u_nom0,u0,min_h,status") and len(rows) == 22
    car = AdaptiveCruise()
    traj = simulate(car, 30)
    scene = car.scene_at(traj, 12)
    np.testing.assert_allclose(scene.obstacles[0, :2], [traj.x[12, 1], 0.0])
    np.testing.assert_allclose(scene.u, [traj.u[12, 0] / car.config.mass, 0.0])
    assert scene.status == SafetyStatus(int(traj.status[12]))
    movie = car.animation(traj, title="test")
    road = [p for p in movie._fig.axes[0].patches if p.get_width() > 100]
    assert road, "the lane is drawn"
    plt.close(movie._fig)
    del movie  # never saved: matplotlib warns when it is collected, here rather than later
    gc.collect()


def test_list_shows_each_default_with_its_unit(capsys):
    assert main(["list", NAME]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[0] == NAME
    table = {line.split()[0]: line.split()[1:3] for line in lines[2:]}
    assert table["mass"] == ["1650", "kg"] and table["headway"] == ["1.8", "s"]
    assert table["v_lead"] == ["14", "m/s"] and table["f1"] == ["5", "N·s/m"]
    assert table["duration"] == ["10", "s"] and table["gamma"] == ["1", "1/s"]
    assert set(table) == {f.name for f in dataclasses.fields(AdaptiveCruiseConfig)}
    assert main(["list"]) == 0
    assert any(line.startswith(NAME) for line in capsys.readouterr().out.splitlines())


def run_with_warnings(capsys, *args: str) -> tuple[dict, str]:
    assert main(["run", NAME, "--json", *args]) == 0
    captured = capsys.readouterr()
    return strict_loads(captured.out), captured.err


def test_warnings_name_a_start_inside_the_headway_and_speeds_beyond_the_bounds(capsys):
    report, err = run_with_warnings(capsys, "--set", "headway=6", "--set", "duration=2")
    assert "warning: the start violates the braking barrier: h(0) = -20 m < 0" in err
    assert "(the gap z0 = 100 m is short of 120 m)" in err
    assert report["violations"] > 0 and report["min_h"] == pytest.approx(-20.0)
    # no braking within 0.3 g gives dh/dt >= 20 m/s at first: the QP is infeasible
    assert 0 < report["qp_infeasible_steps"] <= report["violations"]
    _, err = run_with_warnings(capsys, "--set", "v_desired=40", "--set", "duration=0.5")
    assert "v_desired=40 m/s > v_max = 35 m/s" in err
    _, err = run_with_warnings(capsys, "--set", "duration=0.5")
    assert err == ""


def test_registered_with_sliders_and_a_filter_selector():
    spec = DEMOS[NAME]
    assert spec.make is AdaptiveCruise and spec.config_cls is AdaptiveCruiseConfig
    assert {s.key for s in spec.sliders} == {"gamma", "headway", "v_lead", "gain0"}
    assert [s.choices for s in spec.selectors] == [("no-model", "adaptive", "oracle")]
    config = AdaptiveCruiseConfig()
    assert spec.steps * config.dt >= config.duration  # the step limit covers the duration
    assert AdaptiveCruise.class_k_gains == ("gamma",)


# ------------------------------------------------------------------------------ the window


@pytest.fixture
def window():
    with open_window(NAME, dpi=50) as win:
        yield win


def readout(win: PlayWindow, name: str) -> str:
    lines = dict(line.split(" ", 1) for line in win.readout_text().splitlines())
    return lines[name]


def value_of(win: PlayWindow, label: str) -> float:
    names = win.readout_labels.get_text().splitlines()
    values = win.readout.get_text().splitlines()
    return float(values[names.index(label)].split()[0])


def test_window_steps_and_its_readouts_follow_the_car(window):
    car = window.scenario
    assert value_of(window, "speed v") == 20.0 and value_of(window, "gap z") == 100.0
    assert window.readout.get_text().splitlines()[0] == SafetyStatus.NOMINAL.label
    window.advance(140)
    v, z = car.x
    assert value_of(window, "speed v") == pytest.approx(v, abs=0.005)
    assert value_of(window, "gap z") == pytest.approx(z, abs=0.05)
    assert value_of(window, "barrier h") == pytest.approx(
        car.config.barrier_value(v, z)[0], abs=0.005
    )
    assert value_of(window, "resistance F_r") == pytest.approx(car.config.resistance(v), abs=0.05)
    learned = -car.config.mass * float(car.net.value(car.x[:1])[0])
    assert value_of(window, "learned −mΦ(v)") == pytest.approx(learned, abs=0.05)
    assert abs(learned - car.config.resistance(v)) < 20.0  # it has learned the resistance
    assert window.readout.get_text().splitlines()[0] == car.last.status.label
    assert car.last.status == SafetyStatus.MODIFIED  # braking behind the lead car at 7 s


def test_window_draws_the_cars_and_a_status_coloured_headway_region(window):
    window.advance(140)
    car = window.scenario
    region = window.overlay.artists[0]
    assert region.get_x() == 0.0
    assert region.get_width() == pytest.approx(car.config.required_gap(car.x[0]))
    assert car.config.required_gap(car.x[0]) >= 1.8 * car.x[0]  # headway, then braking
    status_rgb = plt.matplotlib.colors.to_rgb(car.last.status.color)
    assert region.get_facecolor()[:3] == pytest.approx(status_rgb)
    robot = window.renderer._robot
    assert robot.radius == pytest.approx(1.8) and robot.get_facecolor()[:3] == pytest.approx(
        status_rgb
    )
    lead = window.renderer._obstacles.get_paths()[0].get_extents()
    assert (lead.x0 + lead.x1) / 2 == pytest.approx(car.x[1], abs=1e-6)
    labels = [t.get_text() for t in window.ax.get_legend().get_texts()]
    assert "lead car" in labels and "goal" not in labels and len(labels) == 8
    window.freeze()
    window.fig.canvas.draw()
    image = np.asarray(window.fig.canvas.buffer_rgba())[..., :3].astype(float)
    target = np.array(status_rgb) * 255
    assert np.any(np.all(np.abs(image - target) <= 2, axis=-1)), "no ego car drawn"


def test_a_lead_car_beyond_the_view_is_named_at_the_road_edge(window):
    ahead = window.overlay._ahead
    window.advance(5)
    assert not ahead.get_visible()  # the default lead car, 100 m ahead, is in view
    window.sliders["v_lead"].set_val(30.0)  # faster than the ego car will go: it pulls away
    window.advance(200)
    gap = float(window.scenario.x[1])
    assert gap > window.ax.get_xlim()[1]
    assert ahead.get_visible() and ahead.get_text() == f"lead car {gap:.0f} m ahead →"
    mouse(window, "button_press_event", 60.0, 0.0)  # a cut-in brings it back into view
    window.advance(1)
    assert not ahead.get_visible()


def test_a_click_cuts_in_and_the_filter_brakes_until_the_headway_is_back(window):
    """A lead car 10 m ahead at 21.5 m/s: no input keeps h >= 0; the fallback brakes at the
    force bound while the QP is infeasible, and h is back above 0 within 12 s."""
    window.advance(20)
    mouse(window, "button_press_event", 10.0, 0.5)
    mouse(window, "button_release_event", 10.0, 0.5)
    car = window.scenario
    assert car.x[1] == pytest.approx(10.0, abs=0.5)
    window.advance(1)
    assert car.last.status == SafetyStatus.VIOLATED
    assert window.readout.get_text().splitlines()[0] == SafetyStatus.VIOLATED.label
    records = [car.step() for _ in range(240)]
    h = np.array([r.h[0] for r in records])
    infeasible = [r for r in records if not r.qp_feasible]
    assert infeasible and all(r.u[0] == pytest.approx(-car.config.u_bound) for r in infeasible)
    assert np.all(np.isfinite(car.x)) and h[-1] > 0.0 and car.last.status != SafetyStatus.VIOLATED
    mouse(window, "button_press_event", -8.0, 0.0)  # behind the ego car: the nearest gap
    assert car.x[1] == MIN_GAP


def test_dragging_the_lead_car_moves_it_and_the_controls_set_the_knobs(window):
    car = window.scenario
    mouse(window, "button_press_event", 100.0, 0.0)
    mouse(window, "motion_notify_event", 70.0, 1.0)
    mouse(window, "button_release_event", 70.0, 1.0)
    assert car.x[1] == pytest.approx(70.0, abs=0.5)
    window.sliders["headway"].set_val(2.5)
    window.sliders["v_lead"].set_val(20.0)
    window.sliders["gain0"].set_val(5.0)
    window.sliders["gamma"].set_val(3.0)
    assert (car.config.headway, car.config.v_lead, car.config.gamma) == (2.5, 20.0, 3.0)
    assert car.adaptation.gamma_bound == 5.0 and car.adaptation.gain0 == 5.0
    window.selectors["filter"].set_active(2)
    assert car.config.filter == "oracle"
    assert "Add obstacle" not in window.buttons
    window.advance(5)
    h, _ = car.config.barrier_value(*car.x)
    assert value_of(window, "barrier h") == pytest.approx(h, abs=0.01)
    window.reset()
    np.testing.assert_array_equal(car.x, [20.0, 100.0])


def test_readouts_fit_the_window_at_its_default_size():
    with open_window(NAME, dpi=None) as win:
        fig = win.fig
        renderer = fig.canvas.get_renderer()
        names = win.readout_labels.get_window_extent(renderer)
        radio = win.selectors["filter"].ax.get_window_extent(renderer)
        for status in SafetyStatus:
            win.readout.set_text("\n".join([status.label] * len(win.scenario.readouts())))
            values = win.readout.get_window_extent(renderer)
            assert values.x1 <= fig.bbox.width and values.x0 >= names.x1
            assert min(values.y0, names.y0) > radio.y1 + 10  # above the selector and its title


# ------------------------------------------------------------------------- live edits, sweep


def test_live_changes_rebuild_or_reconfigure_what_they_should():
    car = AdaptiveCruise()
    simulate(car, 20)
    theta = car.net.theta.clone()
    car.set_params(hidden=8)
    assert car.net.n_params == AdaptiveCruiseConfig(hidden=8).shape().n_params
    car.set_params(k_theta=0.002)
    assert car.adaptation.k_theta == 0.002 and car.net.n_params != theta.numel()
    car.set_params(f2=0.5)
    assert car.z_bound.value >= car.config.f_bar  # the bound restarted for the new resistance
    car.set_params(k_x=10.0)
    assert car.estimator.k_x == 10.0
    traj = simulate(car, 40, reset=False)
    assert np.all(np.isfinite(traj.x)) and car.metrics(traj)["estimator_bound_violations"] == 0


def random_cruise_settings(rng: np.random.Generator) -> dict[str, float]:
    """A start inside the plain headway, a lead speed, a headway and a gain, at random."""
    values = {
        "v0": float(rng.uniform(5.0, 30.0)),
        "v_lead": float(rng.uniform(0.0, 30.0)),
        "headway": float(rng.uniform(0.8, 2.5)),
        "gamma": float(rng.uniform(0.2, 5.0)),
    }
    values["z0"] = values["headway"] * values["v0"] + float(rng.uniform(1.0, 60.0))
    return values


def test_the_plain_headway_barrier_fails_where_the_brakes_cannot_save_it():
    """The plain barrier z - T_h v: a step that starts with h >= 0 and a feasible QP ends with
    h >= 0 (the sampling allowance), but fast approaches need more than 0.3 g of braking:
    those runs report infeasible steps and brake at the bound there."""
    rng = np.random.default_rng(4)
    infeasible_runs = 0
    for _ in range(5):
        values = random_cruise_settings(rng)
        for kind in ("adaptive", "oracle"):
            config = AdaptiveCruiseConfig(filter=kind, barrier="headway", **values)
            traj = simulate(AdaptiveCruise(config), 160)
            h, tol = traj.h[:, 0], traj.h_tol[:, 0]
            safe_start = (h[:-1] >= -tol[:-1]) & traj.qp_feasible[:-1]
            assert np.all(h[1:][safe_start] >= -tol[1:][safe_start]), (kind, values)
            braking = traj.u[:-1, 0][~traj.qp_feasible[:-1]]
            np.testing.assert_allclose(braking, -config.u_bound)
            infeasible_runs += bool(braking.size)
    assert infeasible_runs > 0  # the sample holds a case the brakes cannot save


def test_the_braking_barrier_keeps_every_safe_random_start_safe_with_a_feasible_qp():
    """The default braking barrier over the same kind of random settings (starts inside it):
    every step's QP is feasible and h never goes below 0, with every filter."""
    rng = np.random.default_rng(4)
    runs = 0
    while runs < 12:
        values = random_cruise_settings(rng)
        if AdaptiveCruiseConfig(**values).barrier_value(values["v0"], values["z0"])[0] < 0:
            continue  # outside the safe set: nothing to keep
        kind = ("adaptive", "oracle", "no-model")[runs % 3]
        car = AdaptiveCruise(AdaptiveCruiseConfig(filter=kind, **values))
        traj = simulate(car, 160)
        report = car.metrics(traj)
        assert report["violations"] == 0 and report["qp_infeasible_steps"] == 0, (kind, values)
        assert report["min_speed"] >= 0.0
        runs += 1


@pytest.mark.parametrize("kind", ["adaptive", "oracle", "no-model"])
def test_every_lead_speed_and_slider_end_keeps_the_headway_from_the_default_start(kind):
    """The whole v_lead range of the window's slider (0 to 30 m/s, a stopped lead car
    included) and the ends of the gamma and headway sliders, from the default start."""
    spec = DEMOS[NAME]
    sliders = {s.key: (s.low, s.high) for s in spec.sliders}
    cases = [{"v_lead": v} for v in np.linspace(*sliders["v_lead"], 5)]
    cases += [{"v_lead": 0.0, key: end} for key in ("gamma", "headway") for end in sliders[key]]
    for case in cases:
        car = AdaptiveCruise(AdaptiveCruiseConfig(filter=kind, **case))
        report = car.metrics(simulate(car, 400, until=car.at_goal))
        assert report["violations"] == 0 and report["min_gap"] > 0.0, case
        assert report["qp_infeasible_steps"] == 0 and report["min_speed"] >= 0.0, case


def test_full_braking_satisfies_the_braking_row_at_every_safe_state():
    """Compatibility: at random safe states, with random gains and model errors, the row of
    the braking barrier holds at u = -c m g, by at least the proven margin; the plain
    barrier's row does not always."""
    rng = np.random.default_rng(7)
    plain_fails = checked = 0
    for _ in range(400):
        config = AdaptiveCruiseConfig(
            v_lead=float(rng.uniform(0.0, 30.0)),
            headway=float(rng.uniform(0.5, 3.0)),
            gamma=float(rng.uniform(0.1, 20.0)),
            force_limit=float(rng.uniform(0.1, 0.8)),
        )
        if config.compatibility_margin() <= 0.0:
            continue  # dt too long for this headway and force bound: warned, not proven
        checked += 1
        v = float(rng.uniform(0.0, config.v_max))
        z = config.required_gap(v) + float(rng.exponential(5.0))
        model, e_bar = float(rng.normal(0.0, 1.0)), float(rng.exponential(0.5))
        A, b, h = config.headway_row(v, z, model, e_bar)
        assert h >= -1e-9
        slack = float(A[0, 0] * -config.u_bound - b[0])
        assert slack >= config.compatibility_margin() - 1e-9
        plain = dataclasses.replace(config, barrier="headway")
        A, b, _ = plain.headway_row(v, z, model, e_bar)
        plain_fails += float(A[0, 0] * -plain.u_bound) < float(b[0])
    assert plain_fails > 0 and checked > 300


def test_the_default_barrier_is_compatible_over_the_window_sliders():
    """Every setting the window's sliders reach keeps a positive compatibility margin."""
    spec = DEMOS[NAME]
    ends = {s.key: (s.low, s.high) for s in spec.sliders if s.key in ("headway", "v_lead")}
    for headway in ends["headway"]:
        for v_lead in ends["v_lead"]:
            config = AdaptiveCruiseConfig(headway=headway, v_lead=v_lead)
            assert config.compatibility_margin() > 0.0, (headway, v_lead)
    short = AdaptiveCruiseConfig(headway=0.5, dt=0.2, gamma=1.0)
    assert short.compatibility_margin() < 0.0
    assert any("sampling allowance" in w for w in AdaptiveCruise(short).warnings())


def test_a_brake_holds_a_stopped_car_and_never_drives_it_backwards():
    car = AdaptiveCruise(AdaptiveCruiseConfig(v0=0.3, z0=5.0, v_lead=0.0, barrier="headway"))
    for _ in range(3):
        car._advance(-car.config.u_bound)
    assert car.x[0] == 0.0 and car.x[1] == pytest.approx(5.0, abs=0.05)
    x_hat = car.estimator.x_hat.copy()
    assert car._advance(-car.config.u_bound) == 0  # held: no substep moved
    np.testing.assert_array_equal(car.estimator.x_hat, x_hat)  # the estimator paused
    assert car._advance(car.config.u_bound) == car.config.n_sub and car.x[0] > 0.0
    report = car.metrics(simulate(AdaptiveCruise(car.config), 200))
    assert report["min_speed"] >= 0.0

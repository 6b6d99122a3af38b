"""`cbfdocs run/list`: the JSON report and one-line errors with exit code 2."""

from __future__ import annotations

import json
import math
import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from cbfdocs.cli import main

REQUIRED = {
    "demo",
    "steps",
    "dt",
    "params",
    "min_h",
    "violations",
    "infeasible_steps",
    "reached_goal",
    "time_to_goal",
    "max_modification",
    "mean_modification",
    "deadlocks_resolved",
}


def run_json(capsys, *args: str) -> dict:
    assert main(["run", "point-robot", "--json", *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_report_has_every_field(capsys):
    report = run_json(capsys)
    assert REQUIRED <= report.keys()
    assert report["demo"] == "point-robot" and report["violations"] == 0
    assert report["reached_goal"] and report["time_to_goal"] > 0


def test_set_reproduces_a_layout(capsys):
    report = run_json(
        capsys,
        "--set",
        "start=-3,0",
        "--set",
        "goal=3,0",
        "--set",
        "obstacles=0,0,1",
        "--set",
        "deadlock=off",
        "--steps",
        "300",
    )
    assert report["params"]["obstacles"] == [[0.0, 0.0, 1.0]]
    assert not report["reached_goal"] and report["deadlocks_resolved"] == 0
    again = run_json(
        capsys,
        "--set",
        "start=-3,0",
        "--set",
        "goal=3,0",
        "--set",
        "obstacles=0,0,1",
        "--set",
        "deadlock=on",
        "--steps",
        "400",
    )
    assert again["reached_goal"] and again["deadlocks_resolved"] >= 1


def test_every_documented_key_is_accepted(capsys):
    report = run_json(
        capsys,
        "--steps",
        "20",
        "--set",
        "alpha=0.5",
        "--set",
        "r_safe=0.1",
        "--set",
        "u_max=2",
        "--set",
        "rho=100",
        "--set",
        "dt=0.02",
        "--set",
        "seed=3",
        "--set",
        "filter=sequential",
    )
    params = report["params"]
    assert (params["alpha"], params["rho"], params["filter"], params["seed"]) == (
        0.5,
        100.0,
        "sequential",
        3,
    )
    assert report["steps"] == 20 and report["dt"] == 0.02


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["run", "nope"], "unknown demo 'nope'"),
        (["run", "point-robot", "--set", "alpha=-1"], "alpha"),
        (["run", "point-robot", "--set", "alpha=abc"], "alpha"),
        (["run", "point-robot", "--set", "bogus=1"], "unknown parameter 'bogus'"),
        (["run", "point-robot", "--set", "alpha"], "KEY=VALUE"),
        (["run", "point-robot", "--set", "r_safe=-1"], "r_safe"),
        (["run", "point-robot", "--set", "dt=0"], "dt"),
        (["run", "point-robot", "--set", "start=1"], "start"),
        (["run", "point-robot", "--set", "start=-2,0.15"], "inside obstacle"),
        (["run", "point-robot", "--set", "obstacles=1,2"], "obstacles"),
        (["run", "point-robot", "--set", "filter=fast"], "filter"),
        (["run", "point-robot", "--set", "deadlock=maybe"], "deadlock"),
        (["run", "point-robot", "--steps", "0"], "steps"),
        (["run", "point-robot", "--steps", "x"], "--steps"),
        (["list", "nope"], "unknown demo"),
        (["run", "double-integrator", "--set", "alpha1=0"], "alpha1"),
        (["run", "double-integrator", "--set", "u_max=-1"], "u_max"),
        (["run", "double-integrator", "--set", "limits=soft"], "limits"),
        (["run", "double-integrator", "--set", "v0=5,0"], "v0"),
        (["run", "double-integrator", "--set", "v_max=0"], "v_max"),
        (["run", "double-integrator", "--set", "seed=1"], "unknown parameter 'seed'"),
        (["run", "rise-observer", "--set", "alpha=1"], "alpha"),
        (["run", "rise-observer", "--set", "k_d=-1"], "k_d"),
        (["run", "rise-observer", "--set", "beta=0"], "beta"),
        (["run", "rise-observer", "--set", "d_bar=-0.5"], "d_bar"),
        (["run", "rise-observer", "--set", "filter=magic"], "filter"),
    ],
)
def test_bad_input_is_one_line_and_exit_code_2(capsys, args, needle):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert needle in err
    assert len(err.strip().splitlines()) == 1


def test_installed_command_has_no_traceback():
    proc = subprocess.run(
        [sys.executable, "-m", "cbfdocs.cli", "run", "point-robot", "--set", "alpha=0"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip() == "cbfdocs: error: alpha=0.0 is out of range: must be > 0"


def test_list_names_the_demo(capsys):
    assert main(["list"]) == 0
    assert "point-robot" in capsys.readouterr().out


def test_save_writes_an_mp4(tmp_path, capsys):
    out = tmp_path / "run.mp4"
    assert main(["run", "point-robot", "--steps", "30", "--save", str(out)]) == 0
    assert out.stat().st_size > 1000
    assert out.read_bytes()[4:8] == b"ftyp"


def test_double_integrator_json_has_hocbf_fields(capsys):
    assert (
        main(
            [
                "run",
                "double-integrator",
                "--json",
                "--steps",
                "200",
                "--set",
                "v0=0.5,0",
                "--set",
                "limits=clip",
                "--set",
                "alpha1=1.5",
            ]
        )
        == 0
    )
    report = json.loads(capsys.readouterr().out)
    assert REQUIRED | {"min_h0", "min_h1", "max_speed", "max_accel"} <= report.keys()
    assert report["params"]["limits"] == "clip" and report["params"]["v0"] == [0.5, 0.0]


def test_rise_observer_json_has_observer_fields(capsys):
    assert (
        main(["run", "rise-observer", "--json", "--steps", "150", "--set", "filter=worst-case"])
        == 0
    )
    report = json.loads(capsys.readouterr().out)
    assert REQUIRED | {"final_estimation_error", "bound_violations"} <= report.keys()
    assert report["params"]["filter"] == "worst-case"


# ------------------------------------------------- experiments a student runs from the shell


def strict_loads(text: str) -> dict:
    """json.loads that refuses Infinity and NaN, as RFC 8259 parsers do."""

    def refuse(constant: str) -> None:
        raise ValueError(f"not JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


@pytest.mark.parametrize(
    "args",
    [
        ["point-robot", "--set", "obstacles="],
        ["double-integrator", "--set", "obstacles=", "--steps", "50"],
        ["rise-observer", "--set", "obstacles=", "--steps", "50"],
        ["point-robot", "--set", "filter=sequential", "--steps", "30"],
    ],
)
def test_every_json_report_is_strict_json(capsys, args):
    assert main(["run", *args, "--json"]) == 0
    report = strict_loads(capsys.readouterr().out)
    if "obstacles=" in args:
        assert report["min_h"] is None and report["min_surface_distance"] is None


def test_a_run_says_why_it_stopped(capsys):
    assert main(["run", "point-robot", "--json"]) == 0
    at_goal = strict_loads(capsys.readouterr().out)
    assert at_goal["stopped"] == "goal" and at_goal["reached_goal"]
    assert main(["run", "point-robot", "--json", "--steps", "20"]) == 0
    short = strict_loads(capsys.readouterr().out)
    assert short["stopped"] == "steps" and not short["reached_goal"]


@pytest.mark.parametrize(
    ("demo", "key", "value"),
    [("point-robot", "u_max", "0.1"), ("double-integrator", "v_max", "0.2")],
)
def test_default_steps_cover_the_slowest_slider_setting(capsys, demo, key, value):
    assert main(["run", demo, "--json", "--set", f"{key}={value}"]) == 0
    report = strict_loads(capsys.readouterr().out)
    assert report["stopped"] == "goal", report["time_to_goal"]


def test_qp_infeasibility_is_counted_even_where_the_status_is_violated(capsys):
    """alpha1 = alpha2 = 8 with a small box: most failed QPs are at already violated states,
    whose status is violated; qp_infeasible_steps counts every one of them."""
    args = ["run", "double-integrator", "--json", "--steps", "400"]
    assert main([*args, "--set", "alpha1=8", "--set", "alpha2=8", "--set", "u_max=0.6"]) == 0
    report = strict_loads(capsys.readouterr().out)
    counts = report["status_counts"]
    assert 0 < counts["infeasible"] < report["qp_infeasible_steps"]
    assert report["qp_infeasible_steps"] <= counts["infeasible"] + counts["violated"]


def test_report_gives_surface_distances_and_active_constraints(capsys):
    assert main(["run", "point-robot", "--json"]) == 0
    report = strict_loads(capsys.readouterr().out)
    per_obstacle = report["surface_distance_per_obstacle"]
    assert len(per_obstacle) == len(report["params"]["obstacles"])
    assert report["min_surface_distance"] == min(per_obstacle)
    # outside every margin (h >= 0) means at least r_safe from every surface, to rounding
    assert report["min_surface_distance"] >= report["params"]["r_safe"] - 1e-9
    assert report["max_active_constraints"] >= 1 and 0 < report["mean_active_constraints"] < 2


def test_command_in_the_report_reproduces_the_run(capsys):
    assert (
        main(["run", "rise-observer", "--json", "--set", "gamma=1.5", "--set", "wind=on@0,off@6"])
        == 0
    )
    first = strict_loads(capsys.readouterr().out)
    words = shlex.split(first["command"])
    assert words[:3] == ["cbfdocs", "run", "rise-observer"]
    assert main([*words[1:], "--json"]) == 0
    again = strict_loads(capsys.readouterr().out)
    assert again == first


def test_csv_writes_the_time_series(tmp_path, capsys):
    out = tmp_path / "series.csv"
    assert main(["run", "point-robot", "--steps", "40", "--csv", str(out)]) == 0
    rows = out.read_text().splitlines()
    header = rows[0].split(",")
    assert header[:3] == ["t", "x0", "x1"] and "surface_distance3" in header
    assert len(rows) == 1 + 41  # 40 steps and the final state
    assert {row.split(",")[header.index("status")] for row in rows[1:]} <= {
        "nominal",
        "modified",
        "infeasible",
        "violated",
    }


@pytest.mark.parametrize("option", ["--save", "--csv"])
def test_bad_output_paths_are_one_line_and_exit_2_with_nothing_written(tmp_path, capsys, option):
    missing = tmp_path / "no" / "such" / "out.mp4"
    assert main(["run", "point-robot", "--steps", "5", option, str(missing)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "does not exist" in err and option in err
    assert main(["run", "point-robot", "--steps", "5", option, str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", ["a.txt", "movie", "clip.gif"])
def test_save_refuses_a_file_name_without_mp4_before_running(tmp_path, capsys, name):
    assert main(["run", "point-robot", "--save", str(tmp_path / name)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--save" in err and "must end in .mp4" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("demo", ["multi-agent", "connectivity", "herding", "point-robot"])
def test_csv_writes_every_demo_with_one_column_per_coordinate(tmp_path, capsys, demo):
    """Group demos (a state per agent) write x<i>_<j> columns, and the JSON is still printed."""
    out = tmp_path / "run.csv"
    assert main(["run", demo, "--steps", "3", "--csv", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    rows = [line.split(",") for line in out.read_text().splitlines()]
    assert len(rows) == 5 and all(len(row) == len(rows[0]) for row in rows)
    header = rows[0]
    n_agents = report["params"].get("n", report["params"].get("n_dogs"))
    if demo == "point-robot":
        assert header[1:3] == ["x0", "x1"] and "surface_distance0" in header
    else:
        assert header[1] == "x0_0" and "surface_distance0" not in header
        assert n_agents is None or header.count("x0_0") == 1
    x = [float(v) for v in rows[1][1 : 1 + sum(h.startswith("x") for h in header)]]
    assert all(math.isfinite(v) for v in x)


def test_json_stays_one_object_with_a_backend_that_prints(capfd):
    """osqp's compiled code prints ("Polishing not needed ...") to the process's stdout."""
    args = ["run", "multi-agent", "--set", "filter=centralized", "--set", "backend=osqp"]
    assert main([*args, "--steps", "10", "--json"]) == 0
    out = capfd.readouterr().out
    assert json.loads(out)["params"]["backend"] == "osqp" and out.count("\n") == 1


def test_error_messages_print_plain_numbers(capsys):
    assert main(["run", "point-robot", "--set", "alpha=-2"]) == 2
    err = capsys.readouterr().err
    assert "alpha=-2.0 is out of range" in err and "np." not in err


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["point-robot", "--set", "alpha=25"], "alpha * dt = 1.25 > 1"),
        (["point-robot", "--set", "goal=-2,0.15"], "lies inside obstacle 0's safety margin"),
        (["double-integrator", "--set", "v0=1.2,0", "--set", "alpha1=0.5"], "h1(x0) ="),
        (["double-integrator", "--set", "v0=1.49,0"], "outside the speed polygon"),
        (["rise-observer", "--set", "gamma=25"], "gamma * dt = 1.25 > 1"),
    ],
)
def test_warnings_are_one_line_each_and_the_run_still_happens(capsys, args, needle):
    assert main(["run", *args, "--steps", "30", "--json"]) == 0
    captured = capsys.readouterr()
    warnings = [line for line in captured.err.splitlines() if line]
    assert any(needle in line for line in warnings), warnings
    assert all(line.startswith("cbfdocs: warning: ") for line in warnings)
    assert strict_loads(captured.out)["steps"] == 30


def test_no_warning_for_the_default_runs(capsys):
    for demo in ("point-robot", "double-integrator", "rise-observer"):
        assert main(["run", demo, "--steps", "5", "--json"]) == 0
        assert capsys.readouterr().err == ""


def test_list_shows_defaults_and_units(capsys):
    assert main(["list", "double-integrator"]) == 0
    lines = capsys.readouterr().out.splitlines()
    row = next(line for line in lines if line.split()[:1] == ["u_max"])
    assert row.split()[1:3] == ["2", "m/s²"]
    row = next(line for line in lines if line.split()[:1] == ["rho"])
    assert row.split()[1] == "off"


@pytest.mark.parametrize(
    ("demo", "fields", "steps"),
    [
        ("point-robot", {"alpha": 16.0}, 800),
        ("point-robot", {"r_safe": 0.6}, 800),
        ("point-robot", {"obstacles": ((0.0, 0.5, 0.5), (0.0, -0.5, 0.5))}, 300),
        ("double-integrator", {"alpha1": 0.75, "alpha2": 0.75, "dt": 0.01}, 600),
        (
            "double-integrator",
            {
                "u_max": 0.6,
                "v0": (1.5, 0.0),
                "start": (-1.6, 0.05),
                "alpha1": 3.0,
                "alpha2": 3.0,
                "kp": 1.0,
                "obstacles": ((0.0, 0.0, 0.5),),
            },
            150,
        ),
        ("rise-observer", {"filter": "worst-case", "vortex": ((0.0, False), (5.0, True))}, 300),
        ("or-corridor", {"filter": "scalar-max"}, 300),
        ("rise-observer", {"gust": True, "noise": 1e-3, "k_d": 30.0}, -600),
        ("multi-agent", {"scenario": "random-goals", "filter": "naive-split", "seed": 2}, 300),
        (
            "multi-agent",
            {"scenario": "circle-swap", "filter": "centralized", "limits": "clip"},
            300,
        ),
        ("adaptive-cruise", {"filter": "no-model"}, 1200),
        ("adaptive-dnn", {"filter": "no-model"}, -240),  # demo 4's filter table
        ("or-corridor", {"filter": "softmax"}, -300),  # demo 6's filter table
    ],
)
def test_a_gallery_row_is_what_its_printed_command_prints(capsys, demo, fields, steps):
    """Gallery tables come from run_config; each prints the command of its row.

    A negative step count stands for a run of every step (``--full``)."""
    from cbfdocs.cli import run_config
    from cbfdocs.scenarios import get_demo

    spec = get_demo(demo)
    report = run_config(demo, spec.config_cls(**fields), abs(steps), full=steps < 0)
    assert ("--full" in report["command"]) == (steps < 0)
    shown = {k: v for k, v in report.items() if not k.startswith("_")}
    words = shlex.split(report["command"])
    assert main([*words[1:], "--json"]) == 0
    assert strict_loads(capsys.readouterr().out) == json.loads(json.dumps(shown))


def test_list_and_other_demos_never_import_torch():
    """torch takes seconds to import: only demo 4 and its cruise preset pay for it."""
    code = (
        "import sys; from cbfdocs.cli import main; "
        "main(['list']); main(['list', 'herding']); "
        "main(['run', 'point-robot', '--steps', '2', '--json']); "
        "assert 'torch' not in sys.modules, 'torch imported'; "
        "main(['list', 'adaptive-cruise']); assert 'torch' in sys.modules"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_a_long_run_reports_its_progress_on_a_terminal(monkeypatch, capsys):
    """At a terminal, a run prints a progress line once it has taken a few seconds (a fake
    clock here, so the test does not depend on this machine's speed)."""
    import cbfdocs.cli as cli_module
    import cbfdocs.sim as sim_module

    ticks = iter(range(0, 10_000, 2))
    real = sim_module.ProgressLine

    def fake_clock_line():
        return real(after=5.0, every=10.0, clock=lambda: float(next(ticks)))

    monkeypatch.setattr(cli_module, "ProgressLine", fake_clock_line)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert main(["run", "point-robot", "--steps", "20", "--set", "goal=9,9", "--json"]) == 0
    err = capsys.readouterr().err.splitlines()
    progress = [line for line in err if line.startswith("cbfdocs: step ")]
    assert progress[0] == "cbfdocs: step 3 of at most 20, 6 s so far, about 34 s to the limit"
    assert len(progress) == 4  # every 10 s of the fake clock: steps 3, 8, 13, 18
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False)
    assert main(["run", "point-robot", "--steps", "20", "--json"]) == 0
    assert capsys.readouterr().err == ""  # logs and pipes get no progress lines


@pytest.mark.parametrize(
    ("args", "steps", "stopped"),
    [
        (["adaptive-cruise", "--set", "duration=100"], 2000, "duration"),  # was cut at 60 s
        (["connectivity", "--set", "scenario=ong2025", "--set", "duration=12"], 1200, "duration"),
    ],
)
def test_a_run_with_a_duration_runs_all_of_it_and_says_so(capsys, args, steps, stopped):
    assert main(["run", *args, "--json"]) == 0
    report = strict_loads(capsys.readouterr().out)
    assert report["steps"] == report["steps_run"] == steps and report["stopped"] == stopped


def test_the_report_gives_the_limit_and_the_steps_run(capsys):
    assert main(["run", "point-robot", "--json"]) == 0
    report = strict_loads(capsys.readouterr().out)
    assert report["stopped"] == "goal" and report["steps_run"] < report["steps"] == 3000


def test_herding_names_what_its_counts_count_and_refuses_dogs_in_contact(capsys):
    assert main(["run", "herding", "--steps", "5", "--json"]) == 0
    report = strict_loads(capsys.readouterr().out)
    assert "dog_status_counts" in report and "status_counts" not in report
    assert sum(report["dog_status_counts"].values()) == 5 * report["params"]["n_dogs"]
    assert main(["run", "herding", "--set", "dogs=0,0;0.1,0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "dogs 0 and 1 start 0.1 m apart" in err


def test_a_preset_brings_its_settings_and_an_explicit_set_wins_and_says_so(capsys):
    assert (
        main(["run", "connectivity", "--set", "scenario=ong2025", "--steps", "3", "--json"]) == 0
    )
    captured = capsys.readouterr()
    report = strict_loads(captured.out)
    assert (report["params"]["n"], report["params"]["delta"], report["params"]["u_max"]) == (
        5,
        0.0,
        None,
    )
    assert report["command"] == "cbfdocs run connectivity --set scenario=ong2025 --steps 3"
    assert captured.err.startswith("cbfdocs: warning: delta=0:")  # the authors' LMI margin
    args = ["run", "connectivity", "--set", "scenario=ong2025", "--set", "delta=0.01"]
    assert main([*args, "--steps", "3", "--json"]) == 0
    captured = capsys.readouterr()
    report = strict_loads(captured.out)
    assert report["params"]["delta"] == 0.01 and report["params"]["n"] == 5
    assert "note: delta=0.01 overrides the ong2025 preset's delta=0" in captured.err
    assert report["command"].endswith("--set scenario=ong2025 --set delta=0.01 --steps 3")
    words = shlex.split(report["command"])  # the command reproduces the run
    assert main([*words[1:], "--json"]) == 0
    assert strict_loads(capsys.readouterr().out)["params"] == report["params"]
    assert (
        main(["run", "multi-agent", "--set", "scenario=robotarium", "--steps", "2", "--json"]) == 0
    )
    params = strict_loads(capsys.readouterr().out)["params"]
    assert (params["d_safe"], params["u_max"], params["dt"]) == (0.17, 0.2, 0.033)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["multi-agent", "--set", "limits=clip"], "limits=clip caps each input after the QP"),
        (["multi-agent", "--set", "non_cooperative=2"], "non_cooperative=2: an agent between"),
        (["or-corridor", "--set", "gates="], "gates='' leaves no gate"),
        (["or-corridor", "--set", "goal=0,5"], "lies in the wall's keep-out band"),
        (["or-corridor", "--set", "filter=softmax"], "filter=softmax does not enforce"),
        (["or-corridor", "--set", "u_max=3", "--set", "dt=0.2"], "the narrowest gate"),
        (["connectivity", "--set", "delta=0"], "delta=0: the LMI"),
        (["adaptive-dnn", "--set", "rho=100"], "rho=100: the slack lets the QP break"),
        (["adaptive-dnn", "--set", "drift_speed=2"], "no admissible input cancels it"),
        (["adaptive-dnn", "--set", "loss=6,9"], "lasts 3 s > certify = 2 s"),
    ],
)
def test_settings_that_undo_a_guarantee_warn_and_still_run(capsys, args, needle):
    assert main(["run", *args, "--steps", "2", "--json"]) == 0
    captured = capsys.readouterr()
    assert needle in captured.err and strict_loads(captured.out)["steps_run"] >= 1


@pytest.mark.parametrize("args", [["--set", "drift=bumps"], ["--set", "gain0=0.01"]])
def test_demo_4s_default_limit_covers_the_settings_its_page_shows(capsys, args):
    assert main(["run", "adaptive-dnn", *args, "--json"]) == 0
    assert strict_loads(capsys.readouterr().out)["stopped"] == "goal"


def test_the_readme_crowd_example_says_what_it_gives(capsys):
    """README: 0 violations and about a fifth at their goals after the default 30 s."""
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    assert "about a fifth of the agents are at their goals" in readme
    args = ["run", "multi-agent", "--set", "n=1000", "--set", "scenario=random-goals"]
    assert main([*args, "--json"]) == 0
    report = strict_loads(capsys.readouterr().out)
    assert report["violations"] == 0 and 0.15 <= report["fraction_reached"] <= 0.3


def test_play_without_a_display_says_why_and_exits_2():
    """matplotlib's Agg backend shows no window: plt.show() would return at once, silently."""
    proc = subprocess.run(
        [sys.executable, "-m", "cbfdocs.cli", "play", "point-robot"],
        capture_output=True,
        text=True,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert "play needs a window" in proc.stderr and "'Agg'" in proc.stderr


@pytest.mark.filterwarnings("ignore:Animation was deleted")
@pytest.mark.parametrize(
    ("demo", "layer"), [("or-corridor", "wall (obstacle)"), ("adaptive-dnn", "true drift")]
)
def test_save_draws_the_demos_own_layers_as_the_gallery_does(tmp_path, capsys, demo, layer):
    """--save uses the scenario's animation: the wall and gates, the drift field."""
    import matplotlib.pyplot as plt

    from cbfdocs.cli import run_config
    from cbfdocs.scenarios import get_demo

    out = tmp_path / "run.mp4"
    assert main(["run", demo, "--steps", "8", "--save", str(out)]) == 0
    assert out.stat().st_size > 1000
    spec = get_demo(demo)
    report = run_config(demo, spec.config_cls(), steps=8)
    movie = report["_scenario"].animation(report["_trajectory"], title="test")
    labels = [
        t.get_text()
        for ax in movie._fig.axes
        if ax.get_legend()
        for t in ax.get_legend().get_texts()
    ]
    assert any(label.startswith(layer) for label in labels), labels
    plt.close(movie._fig)


def test_list_says_what_the_counts_of_group_demos_count(capsys):
    assert main(["list", "multi-agent"]) == 0
    out = capsys.readouterr().out
    assert "report counts:" in out and "infeasible_steps" in out and "agent-steps" in out
    assert "pair-steps" in out
    assert main(["list", "point-robot"]) == 0
    assert "report counts:" not in capsys.readouterr().out  # plain steps: nothing to say


@pytest.mark.filterwarnings("ignore:Animation was deleted")
def test_save_draws_the_sheep_apart_from_the_dogs(tmp_path, capsys):
    import matplotlib.pyplot as plt

    from cbfdocs.cli import run_config
    from cbfdocs.scenarios.herding import HerdingConfig

    out = tmp_path / "herd.mp4"
    assert main(["run", "herding", "--steps", "8", "--save", str(out)]) == 0
    assert out.stat().st_size > 1000
    report = run_config("herding", HerdingConfig(), steps=8)
    movie = report["_scenario"].animation(report["_trajectory"], title="test")
    from cbfdocs.viz.herding import SHEEP_CAPTION

    assert SHEEP_CAPTION.startswith("blue: sheep")
    assert SHEEP_CAPTION in movie._fig.axes[0].get_title()  # the key, under the title
    plt.close(movie._fig)

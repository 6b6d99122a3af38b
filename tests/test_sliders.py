"""Every demo over the whole range of its window's sliders, and what a non-finite state does.

A slider setting is a valid setting: every run that a reader can reach by moving the window's
sliders (ends included, combinations drawn at random, changed while running as the window
does) must finish with a finite state. A non-finite state is a defect and says so.
"""

from __future__ import annotations

import dataclasses
import json
import os
from typing import Any

import numpy as np
import pytest
from windows import open_window

from cbfdocs.cli import main, strict_json_values
from cbfdocs.errors import DefectError, InvalidParameterError
from cbfdocs.params import apply_overrides, changed_settings
from cbfdocs.scenarios import DEMOS, DemoSpec, SliderSpec
from cbfdocs.sim import simulate
from cbfdocs.status import SafetyStatus

RANDOM_COMBINATIONS = 25
SWITCH_STEP = 100  # the sliders move after this many steps, as a reader would mid-run
#: Steps run after the sliders move, and from a start with them: a fixed short horizon
#: (every demo meets its obstacles or neighbours within it); full-length runs of every
#: setting are `make test-full`'s (CBFDOCS_FULL_TESTS=1).
SWEEP_STEPS = None if os.environ.get("CBFDOCS_FULL_TESTS") == "1" else 150


def slider_value(slider: SliderSpec, position: float) -> float | None:
    """The setting at a slider position in [0, 1], as the window sets it."""
    if slider.off_at_low and position == 0.0:
        return None
    if slider.integer:
        return round(slider.low + position * (slider.high - slider.low))
    return slider.low + position * (slider.high - slider.low)


def slider_cases(spec: DemoSpec) -> list[dict[str, float | None]]:
    """Each slider alone at both ends, then random combinations (ends drawn often)."""
    cases: list[dict[str, float | None]] = []
    for slider in spec.sliders:
        cases += [{slider.key: slider_value(slider, end)} for end in (0.0, 1.0)]
    rng = np.random.default_rng(sum(map(ord, spec.name)))
    for _ in range(RANDOM_COMBINATIONS):
        positions = np.where(rng.random(len(spec.sliders)) < 0.3, rng.integers(0, 2), rng.random())
        cases.append(
            {
                s.key: slider_value(s, float(p))
                for s, p in zip(spec.sliders, positions, strict=True)
            }
        )
    return cases


SWEEP = [(name, case) for name, spec in DEMOS.items() for case in slider_cases(spec)]


@pytest.mark.parametrize(
    ("name", "values"), SWEEP, ids=[f"{n}-{i}" for i, (n, _) in enumerate(SWEEP)]
)
def test_every_slider_setting_runs_to_a_finite_state(name: str, values: dict[str, Any]) -> None:
    """A run whose sliders move mid-way (as in the window), and one that starts with them; each
    runs until the goal or ``SWEEP_STEPS`` (a non-finite state raises DefectError). What the
    window and the CLI do next must work too: the readouts, the report as strict JSON."""
    spec = DEMOS[name]
    steps = SWEEP_STEPS or spec.steps
    scenario = spec.make(spec.config_cls())
    first = simulate(scenario, SWITCH_STEP)
    scenario.set_params(**values)
    second = simulate(scenario, steps, reset=False, until=scenario.at_goal)
    assert_window_and_report_work(scenario, second)
    fresh = spec.make(dataclasses.replace(spec.config_cls(), **values))
    from_start = simulate(fresh, steps, until=fresh.at_goal)
    assert_window_and_report_work(fresh, from_start)
    for traj in (first, second, from_start):
        assert set(np.unique(traj.status)) <= {int(s) for s in SafetyStatus}


def assert_window_and_report_work(scenario: Any, traj: Any) -> None:
    """The window's readouts are text, and the run's report is strict JSON."""
    readouts = scenario.readouts()
    assert readouts and all(isinstance(v, str) and v for v in readouts.values())
    text = json.dumps(strict_json_values(scenario.metrics(traj)), allow_nan=False)
    assert json.loads(text)


def test_sweep_covers_every_slider_end() -> None:
    for name, spec in DEMOS.items():
        cases = [values for demo, values in SWEEP if demo == name]
        for slider in spec.sliders:
            seen = {values.get(slider.key, "default") for values in cases}
            assert {slider_value(slider, 0.0), slider_value(slider, 1.0)} <= seen


def test_rise_observer_window_at_the_reported_slider_settings() -> None:
    """The window crashed with gamma = 0.1 and d_bar = 2 (a false infeasible, then NaN)."""
    with open_window("rise-observer", dpi=50) as window:
        window.sliders["gamma"].set_val(0.1)
        window.sliders["d_bar"].set_val(2.0)
        window.advance(80)
        assert not window.paused and np.all(np.isfinite(window.scenario.x))


class _NaNSystem:
    """Dynamics that lose the state: the stand-in for a defect."""

    def f(self, x: np.ndarray) -> np.ndarray:
        return np.zeros_like(x)

    def g(self, x: np.ndarray) -> np.ndarray:
        return np.eye(x.shape[0])

    def step(self, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        return np.full_like(x, np.nan)


def test_non_finite_state_is_a_defect_naming_demo_step_and_settings() -> None:
    spec = DEMOS["point-robot"]
    scenario = spec.make(apply_overrides(spec.config_cls(), ["alpha=0.5", "rho=off"]))
    scenario.system = _NaNSystem()
    with pytest.raises(DefectError) as info:
        simulate(scenario, 5)
    message = str(info.value)
    assert message.startswith("point-robot: step 1 (from t = 0.000 s) gave a non-finite x")
    assert message.endswith("command cbfdocs run point-robot --set alpha=0.5")


def test_window_pauses_on_a_defect_instead_of_raising() -> None:
    with open_window("point-robot", dpi=50) as window:
        window.scenario.system = _NaNSystem()
        window.advance(3)
        assert window.paused and "non-finite" in window.ax.get_xlabel()


def test_cli_reports_a_defect_in_one_line_with_exit_code_1(capsys, monkeypatch) -> None:
    from cbfdocs.scenarios import point_robot

    monkeypatch.setattr(point_robot.PointRobot, "system", _NaNSystem())
    assert main(["run", "point-robot", "--steps", "3"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("cbfdocs: defect: point-robot: step 1") and err.count("\n") == 1


@pytest.mark.parametrize("name", list(DEMOS))
def test_changed_settings_reproduce_the_configuration(name: str) -> None:
    """The ``--set`` options in a defect message give back the same configuration."""
    spec = DEMOS[name]
    rng = np.random.default_rng(7)
    values = {s.key: slider_value(s, float(rng.random())) for s in spec.sliders}
    config = dataclasses.replace(spec.config_cls(), **values)
    assert apply_overrides(spec.config_cls(), changed_settings(config)) == config
    assert changed_settings(spec.config_cls()) == []


SELECTOR_STEPS = 200  # enough to meet every obstacle or neighbour of the default layouts
SELECTOR_SWEEP = [
    (name, selector.key, choice, case)
    for name, spec in DEMOS.items()
    for selector in spec.selectors
    for choice in selector.choices
    for case in slider_cases(spec)[: 2 * len(spec.sliders) + 3]
]


@pytest.mark.parametrize(
    ("name", "key", "choice", "values"),
    SELECTOR_SWEEP,
    ids=[f"{n}-{k}={c}-{i}" for i, (n, k, c, _) in enumerate(SELECTOR_SWEEP)],
)
def test_every_selector_choice_runs_to_a_finite_state(name, key, choice, values) -> None:
    """A window's selectors (e.g. demo 6's filter) with the sliders' ends and combinations.

    A combination the configuration refuses (the Robotarium reference with 1,000 agents) is
    refused with an error naming a parameter and its range, which the window shows; every
    other one runs to a finite state.
    """
    spec = DEMOS[name]
    try:
        config = dataclasses.replace(spec.config_cls(), **{key: choice, **values})
    except InvalidParameterError as exc:
        assert "out of range" in str(exc) and len(str(exc).splitlines()) == 1
        return
    scenario = spec.make(config)
    traj = simulate(scenario, min(spec.steps, SELECTOR_STEPS), until=scenario.at_goal)
    assert np.all(np.isfinite(traj.x)) and np.all(np.isfinite(traj.u))

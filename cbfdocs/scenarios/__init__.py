"""One module per demo, and the registry the CLI and the window look demos up in."""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..errors import UnknownNameError
from .connectivity import ConnectivityConfig, ConnectivityScenario
from .double_integrator import DoubleIntegratorConfig, DoubleIntegratorHOCBF
from .herding import HerdingConfig, HerdingScenario
from .multi_agent import RUN_STEPS as MULTI_AGENT_RUN_STEPS
from .multi_agent import SCENARIOS as MULTI_AGENT_SCENARIOS
from .multi_agent import MultiAgentConfig, MultiAgentScenario, multi_agent_steps
from .or_corridor import FILTERS as OR_CORRIDOR_FILTERS
from .or_corridor import OrCorridor, OrCorridorConfig
from .point_robot import PointRobot, PointRobotConfig
from .rise_observer import RiseObserverConfig, RiseObserverScenario

__all__ = ["DEMOS", "Deferred", "DemoSpec", "SelectorSpec", "SliderSpec", "get_demo"]


@dataclass(frozen=True)
class Deferred:
    """A class of a demo module imported on first use (demo 4 needs torch, which takes
    seconds to import: ``cbfdocs list`` and the other demos never pay for it).

    Attributes
    ----------
    module : str
        Module under :mod:`cbfdocs.scenarios`, e.g. ``"adaptive_dnn"``.
    name : str
        The class's name in it.
    """

    module: str
    name: str

    def resolve(self) -> Any:
        """Import the module and return the class.

        Returns
        -------
        type
            The class.
        """
        return getattr(importlib.import_module(f"{__name__}.{self.module}"), self.name)


@dataclass(frozen=True)
class SliderSpec:
    """A slider of the interactive window.

    Attributes
    ----------
    key : str
        Configuration field it sets.
    low, high : float
        Slider range.
    off_at_low : bool
        The lowest position means "off" (``None``), e.g. no slack.
    integer : bool
        The setting is an integer (e.g. the number of agents): the slider moves in steps of 1.
    """

    key: str
    low: float
    high: float
    off_at_low: bool = False
    integer: bool = False


@dataclass(frozen=True)
class SelectorSpec:
    """A row of radio buttons of the interactive window: one word of a ``choice`` setting.

    Attributes
    ----------
    key : str
        Configuration field it sets (a ``choice`` setting).
    choices : tuple of str
        The words offered, in order (the field's valid choices, or some of them).
    """

    key: str
    choices: tuple[str, ...]


@dataclass(frozen=True)
class DemoSpec:
    """A demo as the CLI and the window see it.

    Attributes
    ----------
    name : str
        Command-line name.
    title : str
        Page title.
    config_ref : type or Deferred
        Its configuration dataclass (read it as ``config_cls``).
    make_ref : callable or Deferred
        Builds the scenario from a configuration (read it as ``make``).
    steps : int
        Default largest number of steps of ``cbfdocs run`` (which stops at the goal): enough
        for the demo's slowest slider setting on its default layout.
    sliders : tuple of SliderSpec
        Sliders of ``cbfdocs play``.
    selectors : tuple of SelectorSpec
        Radio buttons of ``cbfdocs play`` (e.g. the scenario dropdown of demo 5).
    layout_steps : callable, optional
        The default step limit of a configuration, where it depends on more than the demo
        (demo 5's shepherding needs longer than its other layouts); None: ``steps``.
    """

    name: str
    title: str
    config_ref: type | Deferred
    make_ref: Callable[[Any], Any] | Deferred
    steps: int
    sliders: tuple[SliderSpec, ...] = ()
    selectors: tuple[SelectorSpec, ...] = ()
    layout_steps: Callable[[Any], int] | None = None

    @property
    def config_cls(self) -> type:
        """The configuration dataclass (imported now if it was deferred)."""
        ref = self.config_ref
        return ref.resolve() if isinstance(ref, Deferred) else ref

    @property
    def make(self) -> Callable[[Any], Any]:
        """Builds the scenario from a configuration (imported now if it was deferred)."""
        ref = self.make_ref
        return ref.resolve() if isinstance(ref, Deferred) else ref

    def steps_for(self, config: Any) -> int:
        """The default step limit of ``cbfdocs run`` for ``config``.

        Parameters
        ----------
        config : dataclass instance
            The demo's configuration.

        Returns
        -------
        int
            ``layout_steps(config)`` if given, else ``steps``.
        """
        return self.steps if self.layout_steps is None else self.layout_steps(config)


def _steps_to_duration(config: Any) -> int:
    """Steps of a run that stops at its ``duration`` (it never stops short of it)."""
    return max(1, math.ceil(config.duration / config.dt - 1e-9))


def _steps_to_run_length(config: Any) -> int:
    """Steps of a run that stops at its ``run_length`` (connectivity)."""
    return max(1, math.ceil(config.run_length / config.dt - 1e-9))


DEMOS: dict[str, DemoSpec] = {
    "point-robot": DemoSpec(
        "point-robot",
        "2-D point robot with obstacle avoidance and deadlock resolution",
        PointRobotConfig,
        PointRobot,
        3000,  # at u_max = 0.1 m/s the default layout takes about 2,550 steps
        (
            SliderSpec("alpha", 0.1, 10.0),
            SliderSpec("r_safe", 0.0, 1.0),
            SliderSpec("u_max", 0.1, 3.0),
            SliderSpec("rho", 0.0, 1000.0, off_at_low=True),
        ),
    ),
    "double-integrator": DemoSpec(
        "double-integrator",
        "2-D double integrator with high-order CBFs and acceleration limits",
        DoubleIntegratorConfig,
        DoubleIntegratorHOCBF,
        3000,  # at v_max = 0.2 m/s the default layout takes about 2,490 steps
        (
            SliderSpec("alpha1", 0.2, 8.0),
            SliderSpec("alpha2", 0.2, 8.0),
            SliderSpec("u_max", 0.2, 5.0),
            SliderSpec("v_max", 0.2, 3.0),
            SliderSpec("rho", 0.0, 1000.0, off_at_low=True),
        ),
    ),
    "rise-observer": DemoSpec(
        "rise-observer",
        "2-D robot with a RISE disturbance observer and vector-valued CBFs",
        RiseObserverConfig,
        RiseObserverScenario,
        600,  # the slowest slider end (alpha = 1.05) takes about 310 steps
        (
            SliderSpec("alpha", 1.05, 10.0),
            SliderSpec("k_d", 0.1, 10.0),
            SliderSpec("beta", 0.05, 5.0),
            SliderSpec("gamma", 0.1, 10.0),
            SliderSpec("d_bar", 0.0, 2.0),
        ),
    ),
    "adaptive-dnn": DemoSpec(
        "adaptive-dnn",
        "Adaptive deep neural network CBF: online learning and intermittent feedback",
        Deferred("adaptive_dnn", "AdaptiveDNNConfig"),
        Deferred("adaptive_dnn", "AdaptiveDNNScenario"),
        320,  # the slowest settings its page shows (drift=bumps, gain0=0.01) take 12-14 s
        (
            SliderSpec("gain0", 0.01, 10.0),
            SliderSpec("k_theta", 0.0, 0.02),
            SliderSpec("beta0", 0.0, 5.0),
            SliderSpec("theta_max", 5.0, 100.0),
            SliderSpec("gamma", 0.1, 10.0),
        ),
    ),
    "adaptive-cruise": DemoSpec(
        "adaptive-cruise",
        "Adaptive cruise control: a DNN learns the rolling resistance, the headway is kept",
        Deferred("adaptive_cruise", "AdaptiveCruiseConfig"),
        Deferred("adaptive_cruise", "AdaptiveCruise"),
        200,  # the run stops at its duration: 10 s = 200 steps (see layout_steps)
        (
            SliderSpec("gamma", 0.1, 10.0),
            SliderSpec("headway", 0.5, 3.0),
            SliderSpec("v_lead", 0.0, 30.0),
            SliderSpec("gain0", 0.01, 10.0),
        ),
        (SelectorSpec("filter", ("no-model", "adaptive", "oracle")),),
        layout_steps=_steps_to_duration,
    ),
    "multi-agent": DemoSpec(
        "multi-agent",
        "Multi-agent collision avoidance: pairwise CBFs, centralised and decentralised",
        MultiAgentConfig,
        MultiAgentScenario,
        MULTI_AGENT_RUN_STEPS,
        (
            SliderSpec("n", 2, 1000, integer=True),
            SliderSpec("d_safe", 0.1, 1.0),
            SliderSpec("alpha", 0.1, 10.0),
            SliderSpec("u_max", 0.1, 3.0),
        ),
        (
            SelectorSpec("scenario", MULTI_AGENT_SCENARIOS),
            SelectorSpec("filter", ("decentralized", "centralized", "naive-split", "robotarium")),
        ),
        layout_steps=multi_agent_steps,
    ),
    "or-corridor": DemoSpec(
        "or-corridor",
        "OR-Boolean corridor: pass any one gate, with indefinite matrix CBFs",
        OrCorridorConfig,
        OrCorridor,
        300,
        (
            SliderSpec("eps", 0.05, 1.0),
            SliderSpec("c_perp", 0.0, 10.0),
            SliderSpec("alpha", 0.1, 10.0),
            SliderSpec("u_max", 0.1, 3.0),
        ),
        (SelectorSpec("filter", OR_CORRIDOR_FILTERS),),
    ),
    "connectivity": DemoSpec(
        "connectivity",
        "Multi-agent connectivity: matrix CBFs against the scalar lambda_2 CBF",
        ConnectivityConfig,
        ConnectivityScenario,
        1000,  # the runs stop at their duration: 10 s at dt = 0.01 s (see layout_steps)
        (
            SliderSpec("R", 1.0, 3.0),
            SliderSpec("c_alpha", 0.5, 10.0),
            SliderSpec("eps", 0.02, 0.3),
            SliderSpec("n", 3, 20, integer=True),
        ),
        (SelectorSpec("filter", ("mcbf", "scalar-lambda2", "eigen-step")),),
        layout_steps=_steps_to_run_length,
    ),
    "herding": DemoSpec(
        "herding",
        "Multi-robot herding: protect a zone, drive a flock, with high-order CBFs",
        HerdingConfig,
        HerdingScenario,
        300,  # 15 s at the default step
        (
            SliderSpec("n_dogs", 1, 5, integer=True),
            SliderSpec("repulsion", 0.1, 2.0),
            SliderSpec("u_max", 0.2, 3.0),
            SliderSpec("R_P", 0.3, 2.0),
            SliderSpec("alpha1", 0.2, 5.0),
            SliderSpec("alpha2", 0.2, 5.0),
        ),
        (SelectorSpec("preset", ("protect", "drive")),),
    ),
}


def get_demo(name: str) -> DemoSpec:
    """Look a demo up by its command-line name.

    Parameters
    ----------
    name : str
        Command-line name, e.g. ``"point-robot"``.

    Returns
    -------
    DemoSpec
        The demo.

    Raises
    ------
    UnknownNameError
        With the list of known demos.
    """
    if name not in DEMOS:
        raise UnknownNameError(f"unknown demo {name!r}: choose one of {', '.join(DEMOS)}")
    return DEMOS[name]

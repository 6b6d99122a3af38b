r"""Demo 4: a robot learns an unknown drift online with a DNN, kept safe by an adaptive CBF.

The robot moves as :math:`\dot x = f(x) + u` with a drift :math:`f` it does not know
(:mod:`cbfdocs.drifts`: a vortex, a river current, Gaussian bumps, or a teacher network),
bounded by :math:`\bar f` and :math:`L_f`-Lipschitz. A network :math:`\Phi(x, \hat\theta)`
(:class:`cbfdocs.learning.DNN`) learns :math:`f` online from a state-derivative estimator
(:class:`~cbfdocs.learning.DerivativeEstimator`) by least squares
(:class:`~cbfdocs.learning.LeastSquaresAdaptation`), without pre-training. The nominal input
cancels the learned drift, :math:`u_{\mathrm{nom}} = k(x_g - x) - \Phi(x, \hat\theta)`, and
the safety filter keeps every :math:`B_i = r_i^2 - \|x - o_i\|^2 \le 0` with the rows of
:func:`cbfdocs.adaptive_cbf.model_rows`, solved exactly by :func:`cbfdocs.qp.project` with
the box :math:`\|u\|_\infty \le u_{\max}`.

Three filters share everything else (``filter``): ``"no-model"`` assumes :math:`f = 0`,
``"adaptive"`` uses :math:`\Phi` and the margin :math:`\chi_i` of
:func:`~cbfdocs.adaptive_cbf.model_margin`, ``"oracle"`` knows :math:`f`.

Feedback can be lost for scheduled windows (``loss``) or from the window's button. The
last measurement :math:`x_0` is the one at the start of the window; from there an open-loop
predictor runs on the frozen model, the estimator and the adaptation stop, and the filter keeps
the tightened barriers of :func:`~cbfdocs.adaptive_cbf.loss_rows`. For as many steps as
:func:`~cbfdocs.adaptive_cbf.hold_steps` certifies at the start of the loss (the guaranteed
window), every applied input keeps the certificate: the QP's input if the next predicted
state can still hold until the end of that window, the hold input :math:`-\Phi(\hat X)`
otherwise. Trajectories record :math:`h_i = -B_i \ge 0` at the *true* state. See
:doc:`/theory/adaptive_dnn_cbf`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import torch

from ..adaptive_cbf import (
    MARGIN_FORMS,
    MarginForm,
    hold_steps,
    loss_rows,
    model_error_bound,
    model_margin,
    model_rows,
    prediction_model_error,
    predictor_bound_step,
    sampling_allowance,
)
from ..barriers import CircleObstacles
from ..drifts import (
    DRIFT_NAMES,
    GaussianBumps,
    NoDrift,
    RiverDrift,
    TeacherDrift,
    VortexDrift,
)
from ..errors import InvalidParameterError
from ..learning import (
    DNN,
    DerivativeEstimator,
    EstimatorBound,
    LeastSquaresAdaptation,
    NetworkShape,
    estimator_contraction,
)
from ..params import NON_NEGATIVE, POSITIVE, Interval, check_settings, document_fields, setting
from ..qp import project
from ..sim import StepRecord, Trajectory, common_metrics
from .base import (
    ObstacleCourse,
    check_start_clear,
    goal_setting,
    obstacles_setting,
    start_setting,
)
from .rise_observer import FALLBACK_RHO

__all__ = [
    "DRIFT_CHOICES",
    "FILTER_KINDS",
    "MAX_PARAMS",
    "WINDOW_MAX_PARAMS",
    "WORKSPACE",
    "AdaptiveDNNConfig",
    "AdaptiveDNNScenario",
    "check_learning_settings",
    "workspace_grid",
]

FilterKind = Literal["no-model", "adaptive", "oracle"]
#: Largest network: :math:`\Gamma` is :math:`p \times p`, and a step holds a few such matrices
#: (15,000 parameters: 1.8 GB each).
MAX_PARAMS = 15_000
#: Largest network the window's "Rebuild" button builds: 64 wide with 1 block (p = 4,482,
#: :math:`\Gamma` 160 MB, a step in about 0.1 s). Its width and blocks buttons reach 64 wide
#: with 3 blocks (p = 12,802, 1.3 GB, about a second per step): a window would freeze on it,
#: so the button says so and ``cbfdocs run`` runs it instead.
WINDOW_MAX_PARAMS = 5_000
FILTER_KINDS: tuple[str, ...] = ("no-model", "adaptive", "oracle")
#: The ``drift`` choices: the four drifts of :mod:`cbfdocs.drifts`, or off.
DRIFT_CHOICES: tuple[str, ...] = (*DRIFT_NAMES, "off")
#: The region the error maps and the RMS error cover, ``((x_min, x_max), (y_min, y_max))`` (m).
WORKSPACE: tuple[tuple[float, float], tuple[float, float]] = ((-5.5, 5.5), (-3.0, 3.0))
#: The network sees positions divided by this (m): inputs of order one on the workspace.
INPUT_SCALE = 5.0
#: Longest loss window the certificate looks ahead for (s).
CERTIFICATE_HORIZON = 30.0

DEFAULT_OBSTACLES: tuple[tuple[float, float, float], ...] = (
    (-2.0, 0.9, 0.6),
    (0.3, -0.9, 0.7),
    (2.4, 0.6, 0.55),
)

_LS_KEYS = frozenset({"gain0", "kappa0", "beta0", "k_theta", "theta_max"})
_NETWORK_KEYS = frozenset({"hidden", "blocks", "seed", "phi_cap"})
_DRIFT_KEYS = frozenset(
    {"drift", "drift_speed", "drift_scale", "drift_angle", "drift_center", "drift_seed"}
)


def workspace_grid(spacing: float = 0.75) -> np.ndarray:
    """Points of a regular grid over :data:`WORKSPACE`, shape ``(k, 2)``.

    Parameters
    ----------
    spacing : float, optional
        Grid spacing (m).

    Returns
    -------
    numpy.ndarray
        The points (m).
    """
    (x0, x1), (y0, y1) = WORKSPACE
    X, Y = np.meshgrid(np.arange(x0, x1 + 1e-9, spacing), np.arange(y0, y1 + 1e-9, spacing))
    return np.column_stack([X.ravel(), Y.ravel()])


def check_learning_settings(config: Any) -> None:
    """Checks of the learning settings that single fields cannot say (demo 4 and its ACC preset).

    Parameters
    ----------
    config : AdaptiveDNNConfig or AdaptiveCruiseConfig
        A configuration with the fields ``gamma``, ``dt``, ``gain0``, ``kappa0``, ``beta0``,
        ``k_theta``, ``k_x``, ``k_f``, ``n_sub``, ``hidden`` and ``blocks`` and a ``shape()``.

    Raises
    ------
    InvalidParameterError
        If ``gamma dt > 1``, ``k_theta kappa0 dt > 1``, ``beta0 dt >= 1``, ``kappa0 <= gain0``,
        the estimator's substep does not contract, or the network has more than
        :data:`MAX_PARAMS` parameters.
    """
    p = config.shape().n_params
    if p > MAX_PARAMS:
        raise InvalidParameterError(
            f"hidden={config.hidden}, blocks={config.blocks} give p = {p} network parameters: "
            f"out of range, must be <= {MAX_PARAMS} (the gain Gamma is p x p: "
            f"{8 * p * p / 1e9:.3g} GB)"
        )
    for name, value, limit in (
        ("gamma * dt", config.gamma * config.dt, 1.0),
        ("k_theta * kappa0 * dt", config.k_theta * config.kappa0 * config.dt, 1.0),
    ):
        if value > limit:
            raise InvalidParameterError(
                f"{name} = {value:.3g} is out of range: must be <= {limit:g} "
                "(a larger step overshoots)"
            )
    if config.beta0 * config.dt >= 1.0:
        raise InvalidParameterError(
            f"beta0 * dt = {config.beta0 * config.dt:.3g} is out of range: must be < 1"
        )
    if config.kappa0 <= config.gain0:
        raise InvalidParameterError(
            f"kappa0={config.kappa0!r} is out of range: must be > gain0 = {config.gain0!r}"
        )
    a = estimator_contraction(config.k_x, config.k_f, config.dt / config.n_sub)
    if a >= 1.0:
        raise InvalidParameterError(
            f"k_x={config.k_x!r}, k_f={config.k_f!r} with the substep dt/n_sub = "
            f"{config.dt / config.n_sub:g} s give an estimator step of norm {a:.3g} >= 1: "
            "lower the gains or raise n_sub"
        )


@document_fields
@dataclass(frozen=True)
class AdaptiveDNNConfig:
    """Parameters of demo 4; the defaults are the gallery page's defaults.

    Every field can be set from the command line with ``--set KEY=VALUE``. The least-squares
    knobs are the ones CBF Lab's gradient-descent sliders really set: "learning rate" is
    :math:`\\Gamma(0) = \\gamma_0 I` (``gain0``) up to the ceiling ``kappa0``, "weight decay"
    is ``k_theta``, "forgetting" is ``beta0``, "clipping" is the projection radius
    ``theta_max`` (and the output cap ``phi_cap``), "He initialisation" is a rebuild from
    ``seed``.
    """

    start: tuple[float, float] = start_setting((-4.5, 0.0))
    goal: tuple[float, float] = goal_setting((4.5, 0.0))
    obstacles: tuple[tuple[float, float, float], ...] = obstacles_setting(DEFAULT_OBSTACLES)
    filter: FilterKind = setting(
        "adaptive",
        "choice",
        "model of f the filter and the nominal input use: none (f = 0), the DNN, or the truth",
        choices=FILTER_KINDS,
    )
    margin: MarginForm = setting(
        "scalar",
        "choice",
        "form of the margin chi_i: ‖grad B_i‖ e_bar (scalar) or the estimate-aided vector form",
        choices=MARGIN_FORMS,
    )
    drift: str = setting(
        "river", "choice", "the unknown drift f(x), or off", choices=DRIFT_CHOICES
    )
    drift_speed: float = setting(
        0.8,
        "float",
        "drift strength >= 0 (m/s): peak speed, or the bound of the teacher",
        valid=NON_NEGATIVE,
    )
    drift_scale: float = setting(
        1.2,
        "float",
        "drift length scale > 0 (m): vortex core, river half-width, bump width",
        valid=POSITIVE,
    )
    drift_angle: float = setting(-90.0, "float", "direction of the river's flow (deg, 0 = +x)")
    drift_center: tuple[float, float] = setting(
        (0.0, 0.0), "point", "vortex centre, or a point of the river's centre line x,y (m)"
    )
    drift_seed: int = setting(
        1, "int", "seed of the Gaussian bumps and of the teacher's weights", valid=(0, None)
    )
    hidden: int = setting(16, "int", "hidden width of the DNN in [1, 256]", valid=(1, 256))
    blocks: int = setting(1, "int", "residual blocks of the DNN in [0, 8]", valid=(0, 8))
    phi_cap: float = setting(
        10.0, "float", "smooth saturation radius c of Phi > 0 (m/s)", valid=POSITIVE
    )
    seed: int = setting(0, "int", "seed of the He initialisation of the DNN", valid=(0, None))
    gain0: float = setting(
        1.0,
        "float",
        "initial least-squares gain Gamma(0) = gain0 I > 0 ('learning rate')",
        valid=POSITIVE,
    )
    kappa0: float = setting(
        100.0,
        "float",
        "ceiling of ‖Gamma‖ > gain0 (the largest 'learning rate')",
        valid=POSITIVE,
    )
    beta0: float = setting(
        0.5, "float", "forgetting rate beta0 >= 0 (1/s), beta0 dt < 1", valid=NON_NEGATIVE
    )
    k_theta: float = setting(
        1e-3, "float", "weight decay k_theta >= 0, k_theta kappa0 dt <= 1", valid=NON_NEGATIVE
    )
    theta_max: float = setting(
        50.0, "float", "projection radius of theta_hat > 0 ('clipping')", valid=POSITIVE
    )
    k_x: float = setting(20.0, "float", "estimator gain k_x > 0 (1/s)", valid=POSITIVE)
    k_f: float = setting(20.0, "float", "estimator gain k_f > 0 (1/s)", valid=POSITIVE)
    n_sub: int = setting(
        10, "int", "plant/estimator substeps per control step in [1, 1000]", valid=(1, 1000)
    )
    gamma: float = setting(2.0, "float", "CBF gain gamma > 0 (1/s), gamma dt <= 1", valid=POSITIVE)
    r_safe: float = setting(0.2, "float", "safety margin r_safe >= 0 (m)", valid=NON_NEGATIVE)
    u_max: float = setting(
        1.5, "float", "speed limit per input component, u_max > 0 (m/s)", valid=POSITIVE
    )
    rho: float | None = setting(
        None, "float_or_off", "slack weight rho > 0, or off (hard QP)", valid=POSITIVE
    )
    dt: float = setting(
        0.05,
        "float",
        "control step in (0, 1] (s), with gamma dt <= 1, beta0 dt < 1 and "
        "k_theta kappa0 dt <= 1 (at the other defaults: dt <= 0.5)",
        valid=Interval(0, 1, True),
    )
    k: float = setting(1.0, "float", "nominal gain k > 0 (1/s)", valid=POSITIVE)
    loss: tuple[tuple[float, float], ...] = setting(
        ((9.0, 10.0),), "intervals", "feedback-loss windows start,end;... (s), or off"
    )
    certify: float = setting(
        2.0,
        "float",
        "longest loss the filter certifies > 0 (s); it guarantees min(certify, what the "
        "state at the loss start allows)",
        valid=POSITIVE,
    )
    goal_tol: float = setting(0.05, "float", "goal reached radius > 0 (m)", valid=POSITIVE)

    def __post_init__(self) -> None:
        check_settings(self)
        check_learning_settings(self)
        self.shape()
        self.make_drift()
        check_start_clear(np.asarray(self.start, dtype=float), self.make_obstacles())

    def shape(self) -> NetworkShape:
        """The network's shape: 2 inputs, 2 outputs, ``hidden`` and ``blocks``."""
        return NetworkShape(2, 2, self.hidden, self.blocks)

    def contraction(self) -> float:
        """Norm :math:`a` of one estimator substep (see
        :func:`cbfdocs.learning.estimator_contraction`)."""
        return estimator_contraction(self.k_x, self.k_f, self.dt / self.n_sub)

    def make_obstacles(self) -> CircleObstacles:
        """The obstacles as a barrier."""
        return CircleObstacles.from_triples(self.obstacles, self.r_safe)

    def make_drift(self) -> Any:
        """The true drift (see :mod:`cbfdocs.drifts`)."""
        if self.drift == "off":
            return NoDrift()
        if self.drift == "vortex":
            return VortexDrift(self.drift_speed, self.drift_center, self.drift_scale)
        if self.drift == "river":
            return RiverDrift(
                self.drift_speed, self.drift_angle, self.drift_center, self.drift_scale
            )
        if self.drift == "bumps":
            return GaussianBumps.random(
                self.drift_seed, speed=self.drift_speed, width=self.drift_scale, region=WORKSPACE
            )
        return TeacherDrift(
            self.shape(),
            self.drift_seed + 1000,  # never the learner's own initialisation
            self.drift_speed,
            input_scale=INPUT_SCALE,
            cap=self.phi_cap,
        )

    def speed_bound(self, f_bar: float) -> float:
        r"""Largest speed of the robot, :math:`\bar f + \sqrt2\,u_{\max}` (m/s).

        Parameters
        ----------
        f_bar : float
            The drift's bound (m/s).

        Returns
        -------
        float
            The bound.
        """
        return f_bar + math.sqrt(2.0) * self.u_max


@dataclass
class _Loss:
    """The state of a feedback loss in progress."""

    start: float
    x0: np.ndarray
    phi0: np.ndarray
    e0: float
    z_before: float
    f_hat_before: np.ndarray
    x_pred: np.ndarray
    gronwall: float = 0.0
    linear: float = 0.0
    certified: int = 0
    guaranteed: float = 0.0


class AdaptiveDNNScenario(ObstacleCourse):
    """The stepping object of demo 4 (used by the gallery, CLI, window and tests).

    Parameters
    ----------
    config : AdaptiveDNNConfig, optional
        Parameters; defaults are the page's.

    Examples
    --------
    >>> from cbfdocs.scenarios.adaptive_dnn import AdaptiveDNNScenario
    >>> from cbfdocs.sim import simulate
    >>> robot = AdaptiveDNNScenario()
    >>> traj = simulate(robot, steps=100)
    >>> robot.metrics(traj)["violations"]
    0
    """

    name = "adaptive-dnn"
    #: The drifts the window offers as buttons (``toggle_disturbance`` takes one).
    disturbance_names = DRIFT_NAMES
    class_k_gains = ("gamma",)
    #: The window's readouts start higher: this demo has two panels of them.
    readout_top = 0.52  # below the scene legend (14 tight rows), above the demo buttons

    def __init__(self, config: AdaptiveDNNConfig | None = None) -> None:
        self.config = config or AdaptiveDNNConfig()
        self.grid = workspace_grid()
        self.manual_loss = False
        self.reset()

    # ------------------------------------------------------------------ state and set-up

    @property
    def dt(self) -> float:
        """Control step (s)."""
        return self.config.dt

    def reset(self) -> None:
        """Back to the start with a fresh network (He initialisation from ``seed``)."""
        cfg = self.config
        self.x = np.asarray(cfg.start, dtype=float).copy()
        self.goal = np.asarray(cfg.goal, dtype=float).copy()
        self.obstacles = cfg.make_obstacles()
        self.t = 0.0
        self.trail: list[np.ndarray] = [self.x.copy()]
        self.last: StepRecord | None = None
        self.loss: _Loss | None = None
        self.loss_log: list[dict[str, Any]] = []
        self._recovery: tuple[float, float] | None = None
        self._set_drift()
        self.rebuild()

    def rebuild(self) -> None:
        """A fresh network and gain from the configuration; estimator and bound restart."""
        cfg = self.config
        self.net = DNN(cfg.shape(), input_scale=INPUT_SCALE, cap=cfg.phi_cap, seed=cfg.seed)
        self.adaptation = LeastSquaresAdaptation(
            self.net.n_params, cfg.gain0, cfg.kappa0, cfg.beta0, cfg.k_theta, cfg.theta_max
        )
        self.adaptation.project(self.net.theta)
        if self.loss is None:
            self.estimator = DerivativeEstimator(cfg.k_x, cfg.k_f, self.x)
            self.z_bound = EstimatorBound(self.drift.bound)
        else:  # no measurement now: the predictor continues on the new network
            self.loss.phi0 = self.model_at(self.loss.x0)
            self.loss.e0 = self.drift.bound + float(np.linalg.norm(self.loss.phi0))
        self._void_certificate()

    def _set_drift(self) -> None:
        self.drift = self.config.make_drift()
        self.f_grid = self.drift.value(self.grid)
        teacher = getattr(self.drift, "theta_star", None)
        self.theta_star = None if teacher is None else torch.as_tensor(teacher)

    def _void_certificate(self) -> None:
        """A change during a loss: the certificate covered the set-up at its start only."""
        if self.loss is not None:
            self.loss.certified = 0

    def set_params(self, **changes: Any) -> None:
        """Change parameters while running (validated like the configuration).

        The state, goal and obstacles are kept. A new drift restarts the estimator's bound
        (its error may jump); least-squares knobs apply at once (a new ``gain0`` restarts
        :math:`\\Gamma`); a new network shape or seed rebuilds the network. During a feedback
        loss, any change ends the certificate of that loss.

        Parameters
        ----------
        **changes
            Field names of :class:`AdaptiveDNNConfig` and their new values.
        """
        super().set_params(**changes)
        cfg, keys = self.config, set(changes)
        if keys & _DRIFT_KEYS:
            self._set_drift()
            f_hat = self.estimator.estimate(self.x)
            x_tilde = float(np.linalg.norm(self.x - self.estimator.x_hat))
            self.z_bound.restart(math.hypot(x_tilde, self.drift.bound + np.linalg.norm(f_hat)))
            if self.loss is not None:  # the errors at x0 are no longer known
                self.loss.e0 = self.drift.bound + float(np.linalg.norm(self.loss.phi0))
                self.loss.z_before = self.drift.bound + float(
                    np.linalg.norm(self.loss.f_hat_before)
                )
        if keys & _NETWORK_KEYS:
            self.rebuild()
        elif keys & _LS_KEYS:
            self.adaptation.configure(cfg.gain0, cfg.kappa0, cfg.beta0, cfg.k_theta, cfg.theta_max)
            if "gain0" in keys:
                self.adaptation.reset_gain()
            self.adaptation.project(self.net.theta)
        if keys & {"k_x", "k_f"}:
            self.estimator.set_gains(cfg.k_x, cfg.k_f, self.x)
        self._void_certificate()

    def move_obstacle(self, index: int, center: Any) -> None:
        """Move an obstacle (as the base class does); this ends a loss's certificate.

        Parameters
        ----------
        index : int
            Obstacle index.
        center : array_like, shape (2,)
            New centre (m).
        """
        super().move_obstacle(index, center)
        self._void_certificate()

    def add_obstacle(self, center: Any, radius: float) -> None:
        """Add an obstacle (as the base class does); this ends a loss's certificate.

        Parameters
        ----------
        center : array_like, shape (2,)
            Centre (m).
        radius : float
            Radius (> 0, m).
        """
        super().add_obstacle(center, radius)
        self._void_certificate()

    def toggle_disturbance(self, name: str) -> bool:
        """Pick drift ``name``, or switch it off if it is the current one (window buttons).

        Parameters
        ----------
        name : str
            One of :data:`cbfdocs.drifts.DRIFT_NAMES`.

        Returns
        -------
        bool
            Whether drift ``name`` is on now.
        """
        on = self.config.drift != name
        self.set_params(drift=name if on else "off")
        return on

    def disturbance_enabled(self, name: str) -> bool:
        """Whether ``name`` is the current drift.

        Parameters
        ----------
        name : str
            A drift name.

        Returns
        -------
        bool
            True if it is on.
        """
        return self.config.drift == name

    def toggle_feedback(self) -> bool:
        """Lose or restore feedback from the next step on (the window's button).

        Returns
        -------
        bool
            Whether feedback is lost now (by the button; scheduled windows still apply).
        """
        self.manual_loss = not self.manual_loss
        return self.manual_loss

    def feedback_lost(self, t: float) -> bool:
        """Whether the controller gets no measurement at time ``t``.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        bool
            True inside a scheduled window ``[start, end)`` or after the button was pressed.
        """
        tol = 1e-9 * self.config.dt
        scheduled = any(a - tol <= t < b - tol for a, b in self.config.loss)
        return scheduled or self.manual_loss

    def window_buttons(self) -> dict[str, Any]:
        """Extra buttons of the interactive window: feedback, network shape and rebuild.

        Returns
        -------
        dict
            Button label to an action that returns the button's new label (or None).
        """
        widths = (4, 8, 16, 32, 64)
        pending = {"hidden": self.config.hidden, "blocks": self.config.blocks}

        def feedback() -> str:
            return "restore feedback" if self.toggle_feedback() else "cut feedback"

        def width() -> str:
            i = widths.index(pending["hidden"]) if pending["hidden"] in widths else -1
            pending["hidden"] = widths[(i + 1) % len(widths)]
            return f"width {pending['hidden']}"

        def depth() -> str:
            pending["blocks"] = (pending["blocks"] + 1) % 4
            return f"blocks {pending['blocks']}"

        def rebuild() -> None:
            hidden, blocks = pending["hidden"], pending["blocks"]
            p = NetworkShape(2, 2, hidden, blocks).n_params
            if p > WINDOW_MAX_PARAMS:
                raise InvalidParameterError(
                    f"width {hidden}, {blocks} blocks: p = {p:,} > {WINDOW_MAX_PARAMS:,}, too "
                    f"slow for the window; cbfdocs run adaptive-dnn --set hidden={hidden} "
                    f"--set blocks={blocks} runs it"
                )
            self.set_params(hidden=hidden, blocks=blocks)
            self.rebuild()

        return {
            "cut feedback": feedback,
            f"width {self.config.hidden}": width,
            f"blocks {self.config.blocks}": depth,
            "Rebuild": rebuild,
        }

    def window_overlay(self, ax: Any, xlim: tuple[float, float], ylim: tuple[float, float]) -> Any:
        """The extra drawing of the interactive window: true and learned drift, prediction.

        Parameters
        ----------
        ax : matplotlib.axes.Axes
            The scene's axes.
        xlim, ylim : tuple of float
            View limits (m).

        Returns
        -------
        DriftOverlay
            Updated by the window with ``show_scenario(self)``.
        """
        from ..viz.drift import DriftOverlay

        return DriftOverlay(ax, xlim, ylim)

    # --------------------------------------------------------------------------- control

    def _speed(self) -> float:
        return self.config.speed_bound(self.drift.bound)

    def _allowance(self) -> float:
        return sampling_allowance(self.config.dt, self.drift.lipschitz, self._speed())

    def model_at(self, x: np.ndarray) -> np.ndarray:
        """The drift the configured filter assumes at ``x``: 0, :math:`\\Phi(x)` or :math:`f(x)`.

        Parameters
        ----------
        x : numpy.ndarray, shape (2,)
            Position (m).

        Returns
        -------
        numpy.ndarray, shape (2,)
            The model (m/s).
        """
        kind = self.config.filter
        if kind == "adaptive":
            return self.net.value(x)
        if kind == "oracle":
            return np.asarray(self.drift.value(x), dtype=float)
        return np.zeros(2)

    def nominal(self, x: np.ndarray, model: np.ndarray) -> np.ndarray:
        """Go-to-goal input with the model cancelled, :math:`k(x_g - x) - m(x)`, norm-limited.

        Parameters
        ----------
        x : numpy.ndarray, shape (2,)
            Position (measured or predicted) (m).
        model : numpy.ndarray, shape (2,)
            The assumed drift there (m/s).

        Returns
        -------
        numpy.ndarray, shape (2,)
            The nominal input, saturated to norm ``u_max`` (m/s).
        """
        u = self.config.k * (self.goal - x) - model
        speed = float(np.linalg.norm(u))
        if speed > self.config.u_max:
            u = u * (self.config.u_max / speed)
        return u

    def filter(
        self, u_nom: np.ndarray, A: np.ndarray, b: np.ndarray
    ) -> tuple[np.ndarray, bool, float, int]:
        """The exact QP with the box; the least-violating input when it is infeasible.

        Parameters
        ----------
        u_nom : numpy.ndarray, shape (2,)
            Nominal input.
        A, b : numpy.ndarray
            Rows ``A u >= b``.

        Returns
        -------
        u : numpy.ndarray
            Input to apply.
        feasible : bool
            Whether the (hard or configured-slack) QP had a solution.
        delta : float
            Slack used.
        n_active : int
            Number of active rows.
        """
        cfg = self.config
        res = project(u_nom, A, b, lower=-cfg.u_max, upper=cfg.u_max, rho=cfg.rho)
        feasible = bool(res.feasible)
        if not feasible:
            res = project(u_nom, A, b, lower=-cfg.u_max, upper=cfg.u_max, rho=FALLBACK_RHO)
        delta = 0.0 if res.delta is None else float(res.delta)
        return np.asarray(res.u), feasible, delta, int(np.sum(res.active_mask))

    def step(self) -> StepRecord:
        """One control step, with feedback or without (then on the predictor)."""
        lost = self.feedback_lost(self.t)
        if lost and self.loss is None:
            self._begin_loss()
        elif not lost and self.loss is not None:
            self._end_loss()
        record = self._step_lost() if self.loss is not None else self._step_with_feedback()
        self.trail.append(self.x.copy())
        self.last = record
        return record

    def _step_with_feedback(self) -> StepRecord:
        cfg = self.config
        x = self.x
        f_hat = self.estimator.estimate(x)
        z_bar = self.z_bound.value
        phi, jacobian = self.net.value_and_jacobian(x)
        model = {"adaptive": phi, "oracle": None, "no-model": np.zeros(2)}[cfg.filter]
        if model is None:
            model = np.asarray(self.drift.value(x), dtype=float)
        u_nom = self.nominal(x, model)
        B = -self.obstacles.value(x)
        grad_B = -self.obstacles.gradient(x)
        norms = np.linalg.norm(grad_B, axis=1)
        if cfg.filter == "adaptive":
            chi = model_margin(
                grad_B, phi, f_hat, z_bar, self.drift.bound, self._allowance(), cfg.margin
            )
        elif cfg.filter == "oracle":
            chi = norms * self._allowance()
        else:
            chi = np.zeros_like(norms)
        A, b = model_rows(B, grad_B, model, chi, cfg.gamma)
        u, feasible, delta, n_active = self.filter(u_nom, A, b)
        e_bar = model_error_bound(phi, f_hat, z_bar, self.drift.bound)
        record = self._record(
            x, u_nom, u, -B, feasible, delta, n_active, phi, f_hat, e_bar, chi, x, 0.0, False
        )
        self._advance(u, with_feedback=True)
        speed = float(np.linalg.norm(u)) + self.drift.bound
        h = cfg.dt / cfg.n_sub
        self.z_bound.propagate(cfg.contraction(), cfg.n_sub, h, self.drift.lipschitz, speed)
        self.adaptation.step(self.net.theta, jacobian, f_hat - phi, cfg.dt)
        self._track_recovery()
        return record

    def _step_lost(self) -> StepRecord:
        cfg, loss = self.config, self.loss
        assert loss is not None
        X = loss.x_pred
        model = self.model_at(X)
        u_nom = self.nominal(X, model)
        tightened = cfg.filter != "no-model"
        x_bar = min(loss.gronwall, loss.linear)
        if tightened:
            G, L = self._bound_step(loss, X, model)
            A, b, _h_bar = loss_rows(
                X,
                self.obstacles.centers,
                self.obstacles.safe_radii,
                x_bar,
                min(G, L),
                model,
                float(np.linalg.norm(model)) + math.sqrt(2.0) * cfg.u_max,
                cfg.gamma,
                cfg.dt,
            )
        else:  # trusts its prediction: the rows at X without a margin
            G = L = 0.0
            B_hat = -self.obstacles.value(X)
            A, b = model_rows(
                B_hat, -self.obstacles.gradient(X), model, np.zeros(len(B_hat)), cfg.gamma
            )
        u, feasible, delta, n_active = self.filter(u_nom, A, b)
        held = False
        if tightened and loss.certified > 0:
            if not feasible or not self._can_hold_after(loss, X, model, u, G, L):
                u, feasible, held = -model, True, True
            loss.certified -= 1
        h_true = self.obstacles.value(self.x)
        phi_true = self.net.value(self.x)
        f_hat = loss.f_hat_before  # frozen: the last estimate
        record = self._record(
            self.x,
            u_nom,
            u,
            h_true,
            feasible,
            delta,
            n_active,
            phi_true,
            f_hat,
            float("nan"),
            np.full(len(h_true), np.nan),
            X,
            x_bar,
            True,
            held,
        )
        self._advance(u, with_feedback=False)
        loss.x_pred = X + cfg.dt * (model + u)
        loss.gronwall, loss.linear = G, L
        return record

    def _delta(self, loss: _Loss, X: np.ndarray, model: np.ndarray) -> float:
        """Bound on the model error at the predicted state (0 for the oracle)."""
        if self.config.filter == "oracle":
            return 0.0
        return prediction_model_error(
            loss.e0,
            self.drift.lipschitz,
            float(np.linalg.norm(X - loss.x0)),
            float(np.linalg.norm(model - loss.phi0)),
            self.drift.bound,
            float(np.linalg.norm(model)),
        )

    def _bound_step(self, loss: _Loss, X: np.ndarray, model: np.ndarray) -> tuple[float, float]:
        return predictor_bound_step(
            loss.gronwall,
            loss.linear,
            self._delta(loss, X, model),
            self._allowance(),
            self.drift.lipschitz,
            self.drift.bound,
            float(np.linalg.norm(model)),
            self.config.dt,
        )

    def _hold_steps(
        self,
        X: np.ndarray,
        model: np.ndarray,
        gronwall: float,
        linear: float,
        delta: float,
        horizon: int,
    ) -> int:
        return hold_steps(
            np.linalg.norm(X - self.obstacles.centers, axis=1),
            self.obstacles.safe_radii,
            gronwall,
            linear,
            delta,
            self._allowance(),
            self.drift.lipschitz,
            self.drift.bound,
            model,
            self.config.u_max,
            self.config.gamma,
            self.config.dt,
            horizon,
        )

    def _can_hold_after(
        self, loss: _Loss, X: np.ndarray, model: np.ndarray, u: np.ndarray, G: float, L: float
    ) -> bool:
        """Whether, after ``u``, holding stays admissible for the rest of the certified window."""
        remaining = loss.certified - 1
        if remaining <= 0:
            return True
        X_next = X + self.config.dt * (model + u)
        model_next = self.model_at(X_next)
        delta = self._delta(loss, X_next, model_next)
        return self._hold_steps(X_next, model_next, G, L, delta, remaining) >= remaining

    def certifiable_window(self) -> float:
        """The longest loss window the state allows to certify, if feedback were lost now (s).

        Returns
        -------
        float
            :math:`k^*\\Delta t` from :func:`cbfdocs.adaptive_cbf.hold_steps` at the current
            state with the current bound :math:`\\bar e_0`, at most
            30 s (0 for the no-model filter, which does not tighten).
        """
        if self.config.filter == "no-model":
            return 0.0
        model = self.model_at(self.x)
        e0 = self._loss_e0(model)
        delta = 0.0 if self.config.filter == "oracle" else e0
        horizon = round(CERTIFICATE_HORIZON / self.config.dt)
        return self._hold_steps(self.x, model, 0.0, 0.0, delta, horizon) * self.config.dt

    def guaranteed_window(self) -> float:
        """The loss window this filter guarantees if feedback were lost now (s).

        Returns
        -------
        float
            ``min(certify, certifiable_window())``, on the grid of control steps.
        """
        steps = min(
            round(self.config.certify / self.config.dt),
            round(self.certifiable_window() / self.config.dt),
        )
        return steps * self.config.dt

    def _loss_e0(self, model: np.ndarray) -> float:
        if self.config.filter == "oracle":
            return 0.0
        f_hat = self.estimator.estimate(self.x)
        return model_error_bound(model, f_hat, self.z_bound.value, self.drift.bound)

    def _begin_loss(self) -> None:
        model = self.model_at(self.x)
        window = self.guaranteed_window()
        self.loss = _Loss(
            start=self.t,
            x0=self.x.copy(),
            phi0=model.copy(),
            e0=self._loss_e0(model),
            z_before=self.z_bound.value,
            f_hat_before=self.estimator.estimate(self.x),
            x_pred=self.x.copy(),
            certified=round(window / self.config.dt),
            guaranteed=window,
        )
        self.loss_log.append(
            {
                "start": self.t,
                "end": None,
                "guaranteed": window,
                "certifiable": self.certifiable_window(),
                "dwell": None,
            }
        )
        self._recovery = None

    def _end_loss(self) -> None:
        loss = self.loss
        assert loss is not None
        f_hat = loss.f_hat_before  # the last estimate with feedback
        self.estimator.restart(self.x, f_hat)
        jump = self.drift.lipschitz * float(np.linalg.norm(self.x - loss.x0))
        worst = self.drift.bound + float(np.linalg.norm(f_hat))
        self.z_bound.restart(min(worst, loss.z_before + jump))
        floor = EstimatorBound.floor(
            self.config.contraction(),
            self.config.dt / self.config.n_sub,
            self.drift.lipschitz,
            self._speed(),
        )
        self.loss_log[-1]["end"] = self.t
        self._recovery = (self.t, max(loss.z_before, 1.1 * floor))
        self.loss = None

    def _track_recovery(self) -> None:
        """Record the dwell time: feedback needed until the bound is back to its pre-loss value."""
        if self._recovery is None:
            return
        since, target = self._recovery
        if self.z_bound.value <= target:
            self.loss_log[-1]["dwell"] = round(self.t + self.config.dt - since, 9)
            self._recovery = None

    def _advance(self, u: np.ndarray, *, with_feedback: bool) -> None:
        """Hold ``u`` for one control step: plant (and estimator) on ``n_sub`` Euler substeps."""
        cfg = self.config
        h = cfg.dt / cfg.n_sub
        x = self.x
        for _ in range(cfg.n_sub):
            if with_feedback:
                self.estimator.update(x, u, h)
            x = x + h * (u + self.drift.value(x))
        self.x = x
        self.t = self.t + cfg.dt

    def final_record(self) -> StepRecord:
        """The current state, with zero inputs (closes a trajectory)."""
        zero = np.zeros(2)
        phi = self.net.value(self.x)
        lost = self.loss is not None
        f_hat = (
            self.loss.f_hat_before if self.loss is not None else self.estimator.estimate(self.x)
        )
        h = self.obstacles.value(self.x)
        X = self.loss.x_pred if self.loss is not None else self.x
        x_bar = min(self.loss.gronwall, self.loss.linear) if self.loss is not None else 0.0
        e_bar = (
            float("nan")
            if lost
            else model_error_bound(phi, f_hat, self.z_bound.value, self.drift.bound)
        )
        return self._record(
            self.x,
            zero,
            zero,
            h,
            True,
            0.0,
            0,
            phi,
            f_hat,
            e_bar,
            np.full(len(h), np.nan),
            X,
            x_bar,
            lost,
        )

    def _record(
        self,
        x: np.ndarray,
        u_nom: np.ndarray,
        u: np.ndarray,
        h: np.ndarray,
        feasible: bool,
        delta: float,
        n_active: int,
        phi: np.ndarray,
        f_hat: np.ndarray,
        e_bar: float,
        chi: np.ndarray,
        x_pred: np.ndarray,
        x_bar: float,
        lost: bool,
        held: bool = False,
    ) -> StepRecord:
        f = np.asarray(self.drift.value(x), dtype=float)
        phi_grid = self.net.value(self.grid)
        rms = float(np.sqrt(np.mean(np.sum((phi_grid - self.f_grid) ** 2, axis=1))))
        if self.theta_star is not None and self.theta_star.shape == self.net.theta.shape:
            param_error = float(torch.linalg.vector_norm(self.theta_star - self.net.theta))
        else:
            param_error = float("nan")
        return self.make_record(
            x,
            u_nom,
            u,
            h,
            feasible,
            delta=delta,
            n_active=n_active,
            extras={
                "f": f,
                "phi": np.asarray(phi, dtype=float).copy(),
                "f_hat": np.asarray(f_hat, dtype=float).copy(),
                "approx_error": float(np.linalg.norm(f - phi)),
                "estimation_error": float(np.linalg.norm(f - f_hat)),
                "z_bar": self.z_bound.value,
                "e_bar": e_bar,
                "rms_error": rms,
                "f_grid": self.f_grid,
                "phi_grid": phi_grid,
                "theta_norm": float(torch.linalg.vector_norm(self.net.theta)),
                "gamma_norm": self.adaptation.gamma_bound,
                "beta": self.adaptation.forgetting(),
                "param_error": param_error,
                "max_chi": float(np.max(chi, initial=0.0)),
                "lost": lost,
                "x_pred": np.asarray(x_pred, dtype=float).copy(),
                "x_bar": float(x_bar),
                "held": held,
                "drift_on": self.config.drift != "off",
            },
        )

    # --------------------------------------------------------------------- drawing, window

    def readouts(self) -> dict[str, str]:
        """Live values of CBF Lab's "CBF Status" and "DNN Parameters" panels, for the window."""
        last = self.last or self.final_record()
        ex = last.extras
        min_B = -float(np.min(last.h, initial=np.inf))  # max_i B_i
        if self.loss is not None:  # this loss's window, fixed when it began
            feedback = f"lost since {self.loss.start:.2f} s, x̄ = {ex['x_bar']:.3f} m"
            window = f"{self.loss.guaranteed:.2f} s (this loss)"
        else:
            feedback = "on"
            window = f"{self.guaranteed_window():.2f} s (if lost now)"
        return {
            "CBF status": last.status.label,
            "  max B_i(x)": f"{min_B:.3f} m²",
            "  feedback": feedback,
            "  guaranteed": window,
            "DNN parameters": f"p = {self.net.n_params}",
            "  ‖θ̂‖": f"{ex['theta_norm']:.2f}",
            "  ‖Γ‖, β": f"{ex['gamma_norm']:.1f}, {ex['beta']:.3f} 1/s",
            "  ‖f − Φ‖ robot": f"{ex['approx_error']:.3f} m/s",
            "  RMS error": f"{ex['rms_error']:.3f} m/s",
        }

    # --------------------------------------------------------------------------- metrics

    def animation(self, traj: Trajectory, **options: Any) -> Any:
        """The run with the true and learned drift and the feedback losses (as on the page).

        See :meth:`~cbfdocs.scenarios.base.ObstacleCourse.animation`.
        """
        from ..viz.drift import animate_adaptive

        return animate_adaptive(traj, **options)

    def warnings(self) -> list[str]:
        """Settings that are valid but undo part of a guarantee, one sentence each.

        Returns
        -------
        list of str
            The class-K gain against the step, a slack that makes the rows soft, a drift
            the input cannot cancel, and losses longer than the filter certifies.
        """
        cfg = self.config
        out = super().warnings()
        if cfg.rho is not None:
            out.append(
                f"rho={cfg.rho:g}: the slack lets the QP break its rows at a cost, so the "
                "safety guarantee is lost (the hard QP, rho=off, keeps it)"
            )
        if cfg.drift != "off" and cfg.drift_speed >= cfg.u_max:
            out.append(
                f"drift_speed={cfg.drift_speed:g} m/s >= u_max={cfg.u_max:g} m/s: where the "
                "drift is that strong no admissible input cancels it, and the rows may have "
                "no solution (the robot can be carried into an obstacle)"
            )
        for start, end in cfg.loss:
            if end - start > cfg.certify:
                out.append(
                    f"the loss {start:g}-{end:g} s lasts {end - start:g} s > certify = "
                    f"{cfg.certify:g} s: past the certified window nothing is guaranteed"
                )
        return out

    def metrics(self, traj: Trajectory) -> dict[str, Any]:
        """Demo-1 metrics plus the learning and feedback-loss ones.

        Parameters
        ----------
        traj : Trajectory
            A run of this scenario.

        Returns
        -------
        dict
            :func:`cbfdocs.sim.common_metrics` plus ``filter``, ``n_params``,
            ``initial_approximation_error`` and ``final_approximation_error``
            (:math:`\\|f(x) - \\Phi(x, \\hat\\theta)\\|` at the robot, first and last row),
            ``final_rms_error`` (over the workspace grid), ``max_theta_norm`` (the largest
            :math:`\\|\\hat\\theta\\|` of the run: at most ``theta_max``, the projection
            radius; equal to it when the projection acted),
            ``max_gamma_norm`` (the bound :math:`\\bar g \\ge \\|\\Gamma\\|`),
            ``max_estimation_error`` and ``estimator_bound_violations`` (rows with feedback
            where :math:`\\|f - \\hat f\\| > \\bar z`), ``loss_steps``,
            ``violations_during_loss``, ``held_steps`` (steps where the certificate replaced
            the QP's input by the hold input), ``predictor_bound_violations`` (loss rows where
            :math:`\\|x - \\hat X\\| > \\bar x`), ``guaranteed_loss_window`` (the smallest
            window guaranteed at the start of a loss of the run; without a loss, the window
            for a loss at the end of the run), ``dwell_time`` (the longest time with feedback
            after a loss until the estimator's bound is back to its value before the loss;
            None if one never recovers within the run) and ``loss_windows`` (start, end,
            guaranteed window and dwell time of each loss).
        """
        cfg = self.config
        out = common_metrics(traj, cfg.goal_tol)
        ex = traj.extras
        lost = ex["lost"].astype(bool)
        violated = np.any(traj.h < -traj.h_tol, axis=1)
        feedback = ~lost
        est_viol = ex["estimation_error"][feedback] > ex["z_bar"][feedback] * (1 + 1e-9) + 1e-12
        pred_err = np.linalg.norm(traj.x - ex["x_pred"], axis=1)
        windows = [dict(w) for w in self.loss_log]
        if windows:
            guaranteed: float | None = min(w["guaranteed"] for w in windows)
        else:
            guaranteed = self.guaranteed_window()
        dwell = [w["dwell"] for w in windows if w["end"] is not None]
        out.update(
            filter=cfg.filter,
            n_params=self.net.n_params,
            initial_approximation_error=float(ex["approx_error"][0]),
            final_approximation_error=float(ex["approx_error"][-1]),
            final_rms_error=float(ex["rms_error"][-1]),
            max_theta_norm=float(np.max(ex["theta_norm"])),
            max_gamma_norm=float(np.max(ex["gamma_norm"])),
            max_estimation_error=float(np.max(ex["estimation_error"][feedback], initial=0.0)),
            estimator_bound_violations=int(np.sum(est_viol)),
            loss_steps=int(np.sum(lost[:-1])),
            violations_during_loss=int(np.sum(violated & lost)),
            held_steps=int(np.sum(ex["held"])),
            predictor_bound_violations=int(np.sum(pred_err[lost] > ex["x_bar"][lost] + 1e-12)),
            guaranteed_loss_window=guaranteed,
            dwell_time=None if any(d is None for d in dwell) else max(dwell, default=0.0),
            loss_windows=windows,
        )
        return out

r"""The adaptive cruise control preset of demo 4: a DNN learns the rolling resistance online.

The classic case of Ames, Grizzle and Tabuada (CDC 2014): a car of mass :math:`m` follows a
lead car at constant speed :math:`v_L`. With the speed :math:`v` and the gap :math:`z`,

.. math::

    m\dot v = u - F_r(v), \qquad F_r(v) = f_0 + f_1 v + f_2 v^2, \qquad \dot z = v_L - v,

with :math:`m = 1650` kg, :math:`f_0 = 0.1` N, :math:`f_1 = 5` N s/m, :math:`f_2 = 0.25`
N s²/m², :math:`v_L = 14` m/s, a desired speed :math:`v_d = 24` m/s and the wheel force
bounded by :math:`-0.3\,mg \le u \le 0.3\,mg`. The resistance is unknown to the controller: a
network :math:`\Phi(v, \hat\theta)` learns the drift :math:`f(v) = -F_r(v)/m` (m/s²) with the
machinery of demo 4 (:mod:`cbfdocs.learning`). The nominal input drives to :math:`v_d` and
cancels the learned drift, :math:`u_{\mathrm{nom}} = m\big(k(v_d - v) - \Phi(v)\big)`.

Two headway barriers (``--set barrier=...``), kept by the row :math:`\dot h \ge -\gamma h`
with the margin of :func:`cbfdocs.adaptive_cbf.model_error_bound` and a sampling allowance:

- ``headway``: :math:`h = z - T_h v` (time headway :math:`T_h = 1.8` s). It ignores the force
  bound: closing in faster than :math:`T_h c g` (about 5.3 m/s) at :math:`h = 0` needs more
  braking than :math:`c g`, and the QP turns infeasible (shown on the theory page).
- ``braking`` (the default): :math:`h = z - T_h v - \big((v - v_L - T_h a)^+\big)^2/(2a)`
  with a planned deceleration :math:`a = \kappa c g`, :math:`0 < \kappa < 1`: the gap still
  lost while braking at :math:`a` until the closing speed is :math:`T_h a`. Full braking
  gives :math:`\dot h \ge T_h c g (1 - \kappa)` on the whole safe set
  (:func:`braking_headway`), so the QP is feasible at every safe state for every
  :math:`\gamma > 0` whenever the sampling allowance is below that
  (:meth:`AdaptiveCruiseConfig.compatibility_margin`).

The resistance only resists (:math:`F_r \ge 0` for :math:`v \ge 0`), so every filter takes
:math:`\min(\Phi + \bar e, 0)` as the worst drift. A brake holds a stopped car: the speed
never turns negative (the estimator and the learning pause while the car stands still).

The bounds :math:`\bar f = F_r(v_{\max})/m` and :math:`L_f = (f_1 + 2 f_2 v_{\max})/m` hold
on the operating range :math:`0 \le v \le v_{\max}`, which the run reports it stays in.

The run has no goal: ``cbfdocs run adaptive-cruise`` stops at its ``duration`` (10 s by
default: the car speeds up, closes in and brakes to follow the lead car at the headway).
``cbfdocs play adaptive-cruise`` draws the lane in the ego car's frame
(:class:`~cbfdocs.viz.road.RoadOverlay`); a click or a drag on the road puts the lead car at
that gap, as a car cutting in would. When no input within the force bound keeps the headway
(a cut-in that starts outside the safe set, or the plain ``headway`` barrier closing in too
fast for 0.3 g of braking), the QP is infeasible and the fallback is the least-violating
input within the force bound (it brakes at the bound until the headway is back).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

from ..adaptive_cbf import model_error_bound
from ..barriers import CircleObstacles
from ..errors import InvalidParameterError, check_finite_array
from ..learning import (
    DNN,
    DerivativeEstimator,
    EstimatorBound,
    LeastSquaresAdaptation,
    NetworkShape,
    estimator_contraction,
)
from ..params import (
    NON_NEGATIVE,
    POSITIVE,
    Interval,
    check_settings,
    document_fields,
    setting,
)
from ..qp import project
from ..sim import StepRecord, Trajectory
from ..status import SafetyStatus, classify
from ..viz.scene import Scene
from .adaptive_dnn import check_learning_settings
from .base import ObstacleCourse
from .rise_observer import FALLBACK_RHO

__all__ = ["AdaptiveCruise", "AdaptiveCruiseConfig", "braking_headway"]

GRAVITY = 9.81
FilterKind = Literal["no-model", "adaptive", "oracle"]
BarrierKind = Literal["braking", "headway"]
#: Drawn radius of a car in the window (m).
CAR_RADIUS = 1.8
#: Metres drawn per m/s² of acceleration in the window.
ARROW_SCALE = 4.0
#: Nearest gap a click may put the lead car at (m).
MIN_GAP = 1.0
#: The window's view of the road in the ego car's frame ``((x0, x1), (y0, y1))`` (m).
ROAD_VIEW = ((-15.0, 135.0), (-9.0, 9.0))


@document_fields
@dataclass(frozen=True)
class AdaptiveCruiseConfig:
    """Parameters of the adaptive cruise control preset (Ames et al., CDC 2014)."""

    mass: float = setting(
        1650.0, "float", "mass m in [100, 100000] (kg)", valid=Interval(100.0, 100_000.0)
    )
    f0: float = setting(0.1, "float", "rolling resistance f0 >= 0 (N)", valid=NON_NEGATIVE)
    f1: float = setting(5.0, "float", "rolling resistance f1 >= 0 (N·s/m)", valid=NON_NEGATIVE)
    f2: float = setting(0.25, "float", "rolling resistance f2 >= 0 (N·s²/m²)", valid=NON_NEGATIVE)
    v_lead: float = setting(14.0, "float", "lead car speed >= 0 (m/s)", valid=NON_NEGATIVE)
    v_desired: float = setting(24.0, "float", "desired speed > 0 (m/s)", valid=POSITIVE)
    headway: float = setting(1.8, "float", "time headway T_h > 0 (s)", valid=POSITIVE)
    v0: float = setting(20.0, "float", "initial speed >= 0 (m/s)", valid=NON_NEGATIVE)
    z0: float = setting(100.0, "float", "initial gap > 0 (m)", valid=POSITIVE)
    force_limit: float = setting(
        0.3,
        "float",
        "wheel force bound: -force_limit m g <= u <= force_limit m g, force_limit > 0",
        valid=POSITIVE,
    )
    v_max: float = setting(
        35.0, "float", "largest speed of the operating range > 0 (m/s)", valid=POSITIVE
    )
    filter: FilterKind = setting(
        "adaptive", "choice", "model of the resistance", choices=("no-model", "adaptive", "oracle")
    )
    barrier: BarrierKind = setting(
        "braking",
        "choice",
        "headway barrier: braking (accounts for the force bound) or headway (z - T_h v)",
        choices=("braking", "headway"),
    )
    brake_fraction: float = setting(
        0.8,
        "float",
        "share kappa of the braking bound the braking barrier plans with, 0 < kappa < 1",
        valid=Interval(0.0, 1.0, low_open=True, high_open=True),
    )
    gamma: float = setting(1.0, "float", "CBF gain gamma > 0, gamma dt <= 1 (1/s)", valid=POSITIVE)
    k: float = setting(0.5, "float", "speed gain k > 0 (1/s)", valid=POSITIVE)
    hidden: int = setting(
        16, "int", "hidden width in [1, 256], at most 15,000 parameters", valid=(1, 256)
    )
    blocks: int = setting(1, "int", "residual blocks in [0, 8]", valid=(0, 8))
    seed: int = setting(0, "int", "seed of the He initialisation >= 0", valid=(0, None))
    gain0: float = setting(1.0, "float", "initial gain Gamma(0) = gain0 I > 0", valid=POSITIVE)
    kappa0: float = setting(100.0, "float", "ceiling of ‖Gamma‖ > gain0", valid=POSITIVE)
    beta0: float = setting(
        0.5, "float", "forgetting rate >= 0, beta0 dt < 1 (1/s)", valid=NON_NEGATIVE
    )
    k_theta: float = setting(
        1e-3, "float", "weight decay >= 0, k_theta kappa0 dt <= 1", valid=NON_NEGATIVE
    )
    theta_max: float = setting(50.0, "float", "projection radius > 0", valid=POSITIVE)
    k_x: float = setting(20.0, "float", "estimator gain k_x > 0 (1/s)", valid=POSITIVE)
    k_f: float = setting(20.0, "float", "estimator gain k_f > 0 (1/s)", valid=POSITIVE)
    n_sub: int = setting(10, "int", "substeps per control step in [1, 1000]", valid=(1, 1000))
    dt: float = setting(0.05, "float", "control step > 0 (s)", valid=POSITIVE)
    duration: float = setting(
        10.0, "float", "length of a 'cbfdocs run' > 0: the run stops there (s)", valid=POSITIVE
    )

    def __post_init__(self) -> None:
        check_settings(self)
        check_learning_settings(self)

    def shape(self) -> NetworkShape:
        """The network's shape: 1 input (the speed), 1 output, ``hidden`` and ``blocks``."""
        return NetworkShape(1, 1, self.hidden, self.blocks)

    def resistance(self, v: Any) -> Any:
        """:math:`F_r(v) = f_0 + f_1 v + f_2 v^2` (N)."""
        return self.f0 + self.f1 * v + self.f2 * v * v

    @property
    def f_bar(self) -> float:
        """:math:`F_r(v_{\\max})/m`, the bound on :math:`|f|` over the operating range (m/s²)."""
        return float(self.resistance(self.v_max)) / self.mass

    @property
    def lipschitz(self) -> float:
        """:math:`(f_1 + 2f_2 v_{\\max})/m` (1/s)."""
        return (self.f1 + 2.0 * self.f2 * self.v_max) / self.mass

    @property
    def u_bound(self) -> float:
        """The force bound :math:`c\\,m g` (N)."""
        return self.force_limit * self.mass * GRAVITY

    @property
    def planned_deceleration(self) -> float:
        """:math:`a = \\kappa c g`, the deceleration the braking barrier plans with (m/s²);
        ``inf`` for the plain ``headway`` barrier, which plans none."""
        if self.barrier == "headway":
            return math.inf
        return self.brake_fraction * self.force_limit * GRAVITY

    def barrier_value(self, v: float, z: float) -> tuple[float, float]:
        """The headway barrier and its slope in the speed at :math:`(v, z)`.

        Parameters
        ----------
        v, z : float
            Speed (m/s) and gap (m).

        Returns
        -------
        h : float
            :math:`h(v, z)` (m).
        dh_dv : float
            :math:`\\partial h/\\partial v` (s); :math:`\\partial h/\\partial z = 1`.
        """
        return braking_headway(v, z, self.v_lead, self.headway, self.planned_deceleration)

    def headway_row(
        self, v: float, z: float, model: float, e_bar: float
    ) -> tuple[np.ndarray, np.ndarray, float]:
        r"""The filter's row :math:`A u \ge b` at :math:`(v, z)`, and the barrier value.

        .. math::

            \dot h = (v_L - v) + \frac{\partial h}{\partial v}\Big(\frac{u}{m} + f\Big)
            \ge -\gamma h + \frac{K\Delta t}{2}
            \quad\text{for every } f \le \min(\Phi + \bar e,\ 0),

        the worst case of a drift within :math:`\bar e` of the model :math:`\Phi` that
        never pushes the car on (:math:`\partial h/\partial v < 0`).

        Parameters
        ----------
        v, z : float
            Speed (m/s) and gap (m).
        model : float
            The filter's model of the drift :math:`f(v)` (m/s²).
        e_bar : float
            Bound on the model's error (m/s²).

        Returns
        -------
        A : numpy.ndarray, shape (1, 1)
            Row coefficient (1/kg·s).
        b : numpy.ndarray, shape (1,)
            Row bound (m/s).
        h : float
            Barrier value (m).
        """
        h, slope = self.barrier_value(v, z)
        worst_drift = min(model + e_bar, 0.0)
        A = np.array([[slope / self.mass]])
        b = np.array(
            [-self.gamma * h - (self.v_lead - v) - slope * worst_drift + self.sampling_allowance()]
        )
        return A, b, h

    def required_gap(self, v: Any) -> Any:
        """The gap at which the barrier is 0 at speed ``v``: :math:`z - h(v, z)` (m).

        Parameters
        ----------
        v : float or array_like
            Speed(s) (m/s).

        Returns
        -------
        float or numpy.ndarray
            The headway region's length, drawn on the road.
        """
        speeds = np.asarray(v, dtype=float)
        gaps = np.array([-self.barrier_value(float(s), 0.0)[0] for s in speeds.ravel()])
        return gaps.reshape(speeds.shape) if speeds.ndim else float(gaps[0])

    def sampling_allowance(self) -> float:
        r"""How much the row asks beyond :math:`\dot h \ge -\gamma h` to cover one step.

        With the input held over a step, :math:`|\mathrm d\dot h/\mathrm dt| \le K`,

        .. math::

            K = a_{\max}\Big(1 + \frac{a_{\max}}{a} + c_{\max} L_f\Big), \qquad
            a_{\max} = c g + \bar f, \quad
            c_{\max} = T_h + \frac{(v_{\max} - v_L - T_h a)^+}{a}

        (:math:`a_{\max}/a` and the second part of :math:`c_{\max}` vanish for the plain
        barrier), so asking :math:`\dot h \ge -\gamma h + K\,\Delta t/2` at the sample gives
        :math:`h_{k+1} \ge (1 - \gamma\Delta t)\,h_k`.

        Returns
        -------
        float
            :math:`K\,\Delta t/2` (m/s).
        """
        a_max = self.u_bound / self.mass + self.f_bar
        a = self.planned_deceleration
        c_max = self.headway
        if math.isfinite(a):
            c_max += max(self.v_max - self.v_lead - self.headway * a, 0.0) / a
        curvature = a_max / a if math.isfinite(a) else 0.0
        return 0.5 * self.dt * a_max * (1.0 + curvature + c_max * self.lipschitz)

    def compatibility_margin(self) -> float:
        r"""What full braking leaves of the row at a safe state, at worst (m/s).

        For the ``braking`` barrier, full braking gives :math:`\dot h \ge T_h c g(1-\kappa)`
        wherever :math:`h \ge 0` and :math:`v \ge 0`; the row asks for the sampling
        allowance on top of :math:`-\gamma h \le 0`. A margin :math:`\ge 0` means the QP is
        feasible at every safe state, for every :math:`\gamma > 0` and every model error
        (:func:`braking_headway`). The plain ``headway`` barrier has no such bound: its worst
        case is a closing speed of :math:`v_{\max}` (the margin is then negative).

        Returns
        -------
        float
            :math:`T_h c g (1-\kappa) - K\Delta t/2` for ``braking``;
            :math:`T_h c g - v_{\max} - K\Delta t/2` for ``headway``.
        """
        cg = self.force_limit * GRAVITY
        if self.barrier == "headway":
            return self.headway * cg - self.v_max - self.sampling_allowance()
        return self.headway * cg * (1.0 - self.brake_fraction) - self.sampling_allowance()


def braking_headway(
    v: float, z: float, v_lead: float, headway: float, decel: float
) -> tuple[float, float]:
    r"""The braking-aware headway barrier and its slope in the speed.

    .. math::

        h(v, z) = z - T_h v - \frac{\big((v - v_L - T_h a)^+\big)^2}{2a}, \qquad
        \frac{\partial h}{\partial v} = -T_h - \frac{(v - v_L - T_h a)^+}{a}.

    Braking at :math:`a` from closing speed :math:`w = v - v_L`, the time headway
    :math:`z - T_h v` keeps falling until :math:`w = T_h a`, by
    :math:`(w - T_h a)^2/(2a)`: :math:`h \ge 0` says that much gap is still there. The
    function is :math:`C^1`. With a braking deceleration of at least :math:`c g > a`
    (:math:`a = \kappa c g`), :math:`\dot h \ge T_h (c g - a)` at every state with
    :math:`v \ge 0` (both branches: for :math:`s = w - T_h a > 0`,
    :math:`\dot h \ge -w + (T_h + s/a)\,c g = T_h(c g - a) + s(c g/a - 1)`; otherwise
    :math:`\dot h \ge -w + T_h c g \ge T_h(c g - a)`). ``decel = inf`` gives the plain time
    headway :math:`z - T_h v`.

    Parameters
    ----------
    v, z : float
        Speed (m/s) and gap (m).
    v_lead : float
        Lead car's speed (m/s).
    headway : float
        Time headway :math:`T_h` (s).
    decel : float
        Planned deceleration :math:`a > 0` (m/s²), or ``inf``.

    Returns
    -------
    h : float
        Barrier value (m).
    dh_dv : float
        :math:`\partial h/\partial v` (s).

    Examples
    --------
    A stopped lead car 100 m ahead at 20 m/s, planning with 0.8 of 0.3 g: 11.24 m to spare.

    >>> h, slope = braking_headway(20.0, 100.0, 0.0, 1.8, 0.8 * 0.3 * 9.81)
    >>> round(h, 2), round(slope, 2)
    (11.24, -8.49)
    >>> braking_headway(20.0, 100.0, 0.0, 1.8, float("inf"))
    (64.0, -1.8)
    """
    excess = v - v_lead - headway * decel if math.isfinite(decel) else 0.0
    excess = max(excess, 0.0)
    h = z - headway * v - (excess * excess / (2.0 * decel) if excess > 0.0 else 0.0)
    return h, -headway - (excess / decel if excess > 0.0 else 0.0)


#: Configuration fields that rebuild the network, set the least-squares law, the estimator or
#: the bounds of the resistance when changed while running.
_NETWORK_KEYS = frozenset({"hidden", "blocks", "seed"})
_LS_KEYS = frozenset({"gain0", "kappa0", "beta0", "k_theta", "theta_max"})
_ESTIMATOR_KEYS = frozenset({"k_x", "k_f", "n_sub", "dt"})
_BOUND_KEYS = frozenset({"mass", "f0", "f1", "f2", "v_max"})


class AdaptiveCruise(ObstacleCourse):
    """The stepping object of the cruise control preset (gallery, CLI, window and tests).

    Its state is :math:`x = (v, z)`. In the window (``cbfdocs play adaptive-cruise``) it is
    drawn in the ego car's frame: the ego car at the origin, the lead car at :math:`(z, 0)`.

    Parameters
    ----------
    config : AdaptiveCruiseConfig, optional
        Parameters; defaults are Ames et al.'s.

    Examples
    --------
    >>> from cbfdocs.scenarios.adaptive_cruise import AdaptiveCruise
    >>> from cbfdocs.sim import simulate
    >>> car = AdaptiveCruise()
    >>> traj = simulate(car, 1000, until=car.at_goal)  # stops at the 10 s duration
    >>> len(traj) - 1, car.metrics(traj)["violations"]
    (200, 0)
    """

    name = "adaptive-cruise"
    class_k_gains = ("gamma",)
    obstacles_editable = False
    window_hint = "click or drag on the road: put the lead car at that gap (a cut-in)"
    #: The window's readouts start high: the road is a thin strip, the filter selector below.
    readout_top = 0.80
    #: :class:`~cbfdocs.viz.SceneRenderer` options of the window: car-sized markers, and the
    #: road's own legend (:class:`~cbfdocs.viz.road.RoadOverlay`).
    scene_options: ClassVar[dict[str, Any]] = {
        "robot_radius": CAR_RADIUS,
        "arrow_scale": ARROW_SCALE,
        "legend": False,
    }

    def __init__(self, config: AdaptiveCruiseConfig | None = None) -> None:
        self.config = config or AdaptiveCruiseConfig()
        self.reset()

    @property
    def dt(self) -> float:
        """Control step (s)."""
        return self.config.dt

    def reset(self) -> None:
        """Back to the start with a fresh network."""
        cfg = self.config
        self.x = np.array([cfg.v0, cfg.z0])
        self.t = 0.0
        self.goal = np.array([cfg.v_desired, 0.0])
        self.obstacles = CircleObstacles.from_triples(())
        self.trail: list[np.ndarray] = [np.zeros(2)]
        self.last: StepRecord | None = None
        self.rebuild()
        self.estimator = DerivativeEstimator(cfg.k_x, cfg.k_f, self.x[:1])
        self.z_bound = EstimatorBound(cfg.f_bar)
        self._contraction = estimator_contraction(cfg.k_x, cfg.k_f, cfg.dt / cfg.n_sub)

    def rebuild(self) -> None:
        """A fresh network (He initialisation from ``seed``) and least-squares gain."""
        cfg = self.config
        self.net = DNN(cfg.shape(), input_scale=30.0, cap=10.0, seed=cfg.seed)
        self.adaptation = LeastSquaresAdaptation(
            self.net.n_params, cfg.gain0, cfg.kappa0, cfg.beta0, cfg.k_theta, cfg.theta_max
        )

    def drift(self, v: Any) -> Any:
        """The true drift :math:`-F_r(v)/m` (m/s²)."""
        return -self.config.resistance(v) / self.config.mass

    def at_goal(self) -> bool:
        """Has the run reached its ``duration``? (The stopping rule of ``cbfdocs run``.)"""
        return self.t >= self.config.duration - 0.5 * self.config.dt

    def step(self) -> StepRecord:
        """Estimate, filter, then advance the car and the estimator through one step."""
        cfg = self.config
        v, z = self.x
        f_hat = self.estimator.estimate(self.x[:1])
        z_bar = self.z_bound.value
        phi, jacobian = self.net.value_and_jacobian(self.x[:1])
        model = {"adaptive": float(phi[0]), "oracle": float(self.drift(v)), "no-model": 0.0}[
            cfg.filter
        ]
        u_nom = np.array([cfg.mass * (cfg.k * (cfg.v_desired - v) - model)])
        if cfg.filter == "adaptive":
            e_bar = model_error_bound(phi, f_hat, z_bar, cfg.f_bar)
        else:
            e_bar = 0.0
        A, b, h = cfg.headway_row(v, z, model, e_bar)
        res = project(u_nom, A, b, lower=-cfg.u_bound, upper=cfg.u_bound)
        feasible = bool(res.feasible)
        if not feasible:  # the least-violating input: the slack weighed in the row's units
            rho = FALLBACK_RHO / float(A[0, 0]) ** 2  # (a force of 1 N moves the row by A)
            res = project(u_nom, A, b, lower=-cfg.u_bound, upper=cfg.u_bound, rho=rho)
        u = np.asarray(res.u)
        self.check_finite(u_nom=u_nom, u=u, h=np.array([h]))
        record = StepRecord(
            t=self.t,
            x=self.x.copy(),
            u_nom=u_nom,
            u=u,
            h=np.array([h]),
            h_tol=np.array([1e-9 * max(1.0, cfg.z0)]),
            status=classify(bool(h < -1e-9 * max(1.0, cfg.z0)), feasible, u_nom, u),
            goal=np.array([cfg.v_desired, 0.0]),
            obstacles=np.zeros((0, 4)),
            n_active=int(np.sum(res.active_mask)),
            qp_feasible=feasible,
            extras={
                "f": float(self.drift(v)),
                "phi": float(phi[0]),
                "approx_error": abs(float(self.drift(v)) - float(phi[0])),
                "e_bar": float(e_bar),
                "z_bar": z_bar,
                "estimation_error": abs(float(self.drift(v)) - float(f_hat[0])),
            },
        )
        moving = self._advance(float(u[0]))
        speed = abs(float(u[0])) / cfg.mass + cfg.f_bar
        hs = cfg.dt / cfg.n_sub
        if moving:
            self.z_bound.propagate(self._contraction, moving, hs, cfg.lipschitz, speed)
            self.adaptation.step(self.net.theta, jacobian, f_hat - phi, moving * hs)
        self.last = record
        return record

    def _advance(self, u: float) -> int:
        """Advance the car and the estimator by one step; return the substeps it moved.

        A brake holds a stopped car: when the speed would turn negative it is 0 instead, and
        while the car stands still the estimator, which measures the speed, pauses.
        """
        cfg = self.config
        hs = cfg.dt / cfg.n_sub
        v, z = self.x
        moving = 0
        for _ in range(cfg.n_sub):
            acceleration = u / cfg.mass + self.drift(v)
            if v <= 0.0 and acceleration <= 0.0:  # held by the brake
                v, z = 0.0, z + hs * cfg.v_lead
                continue
            self.estimator.update(np.array([v]), np.array([u / cfg.mass]), hs)
            v, z = max(v + hs * acceleration, 0.0), z + hs * (cfg.v_lead - v)
            moving += 1
        self.x = np.array([v, z])
        self.t += cfg.dt
        return moving

    def final_record(self) -> StepRecord:
        """The current state with zero inputs (closes a trajectory)."""
        cfg = self.config
        v, z = self.x
        h, _ = cfg.barrier_value(float(v), float(z))
        phi = float(self.net.value(self.x[:1])[0])
        f_hat = float(self.estimator.estimate(self.x[:1])[0])
        return StepRecord(
            t=self.t,
            x=self.x.copy(),
            u_nom=np.zeros(1),
            u=np.zeros(1),
            h=np.array([h]),
            h_tol=np.array([1e-9 * max(1.0, cfg.z0)]),
            status=SafetyStatus.VIOLATED if h < -1e-9 * max(1.0, cfg.z0) else SafetyStatus.NOMINAL,
            goal=np.array([cfg.v_desired, 0.0]),
            obstacles=np.zeros((0, 4)),
            extras={
                "f": float(self.drift(v)),
                "phi": phi,
                "approx_error": abs(float(self.drift(v)) - phi),
                "e_bar": float("nan"),
                "z_bar": self.z_bound.value,
                "estimation_error": abs(float(self.drift(v)) - f_hat),
            },
        )

    # --------------------------------------------------------------------- live edits

    def set_params(self, **changes: Any) -> None:
        """Change parameters while running (validated like the configuration).

        Speed and gap are kept (``v0`` and ``z0`` apply at the next reset). A new network
        shape or seed rebuilds the network; least-squares knobs apply at once (a new
        ``gain0`` restarts :math:`\\Gamma`); new estimator gains keep :math:`\\hat f`
        continuous; a new resistance or ``v_max`` restarts the estimator's bound.

        Parameters
        ----------
        **changes
            Field names of :class:`AdaptiveCruiseConfig` and their new values.
        """
        super().set_params(**changes)
        cfg, keys = self.config, set(changes)
        if keys & _NETWORK_KEYS:
            self.rebuild()
        elif keys & _LS_KEYS:
            self.adaptation.configure(cfg.gain0, cfg.kappa0, cfg.beta0, cfg.k_theta, cfg.theta_max)
            if "gain0" in keys:
                self.adaptation.reset_gain()
            self.adaptation.project(self.net.theta)
        if keys & _ESTIMATOR_KEYS:
            self.estimator.set_gains(cfg.k_x, cfg.k_f, self.x[:1])
            self._contraction = estimator_contraction(cfg.k_x, cfg.k_f, cfg.dt / cfg.n_sub)
        if keys & (_BOUND_KEYS | _ESTIMATOR_KEYS):
            f_hat = self.estimator.estimate(self.x[:1])
            x_tilde = float(abs(self.x[0] - self.estimator.x_hat[0]))
            self.z_bound.restart(math.hypot(x_tilde, cfg.f_bar + abs(float(f_hat[0]))))
        self.goal = np.array([cfg.v_desired, 0.0])

    def set_gap(self, gap: float) -> None:
        """Put the lead car ``gap`` metres ahead (at least ``MIN_GAP``): a car cutting in.

        Parameters
        ----------
        gap : float
            New gap :math:`z` (m).
        """
        value = float(check_finite_array("gap", gap, ()))
        self.x = np.array([self.x[0], max(MIN_GAP, value)])

    def set_goal(self, goal: Any) -> None:
        """A click on the road: put the lead car at the clicked distance (see :meth:`set_gap`).

        Parameters
        ----------
        goal : array_like, shape (2,)
            The clicked point in the ego car's frame (m).
        """
        self.set_gap(check_finite_array("point", goal, (2,))[0])

    def handle_at(self, x: float, y: float) -> int | None:
        """0 when a press at ``(x, y)`` grabs the lead car, else None (for the window).

        Parameters
        ----------
        x, y : float
            The point in the ego car's frame (m).

        Returns
        -------
        int or None
            The lead car's handle.
        """
        near = abs(x - float(self.x[1])) <= 2 * CAR_RADIUS and abs(y) <= 2 * CAR_RADIUS
        return 0 if near else None

    def move_obstacle(self, index: int, center: Any) -> None:
        """Drag the lead car (handle 0) to ``center``: its gap becomes ``center[0]``.

        Parameters
        ----------
        index : int
            0, the lead car.
        center : array_like, shape (2,)
            New position in the ego car's frame (m).
        """
        if index != 0:
            raise InvalidParameterError(f"handle {index} is out of range: the lead car is 0")
        self.set_goal(center)

    def add_obstacle(self, center: Any, radius: float) -> None:
        """The road has no obstacles to add (the window offers no such button).

        Parameters
        ----------
        center : array_like, shape (2,)
            Ignored.
        radius : float
            Ignored.
        """
        raise InvalidParameterError("adaptive-cruise: the road has no obstacles to add")

    # ------------------------------------------------------------------ drawing, window

    def view_limits(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The window's view of the road in the ego car's frame (m).

        Returns
        -------
        tuple
            ``((x_min, x_max), (y_min, y_max))``.
        """
        return ROAD_VIEW

    def scene(self) -> Scene:
        """The road in the ego car's frame: ego car at the origin, lead car at ``(z, 0)``.

        The input arrows are the accelerations :math:`u/m` (m/s²) along the lane.

        Returns
        -------
        Scene
            For :class:`~cbfdocs.viz.SceneRenderer` (with ``scene_options``).
        """
        last = self.last or self.final_record()
        return self._road_scene(float(self.x[1]), last.status, last.u_nom, last.u)

    def scene_at(self, traj: Trajectory, k: int) -> Scene:
        """The road scene of row ``k`` of a run (for :func:`cbfdocs.viz.animate`).

        Parameters
        ----------
        traj : Trajectory
            A run of this preset.
        k : int
            Row index.

        Returns
        -------
        Scene
            As :meth:`scene` draws the car now.
        """
        status = SafetyStatus(int(traj.status[k]))
        return self._road_scene(float(traj.x[k, 1]), status, traj.u_nom[k], traj.u[k])

    def _road_scene(
        self, gap: float, status: SafetyStatus, u_nom: np.ndarray, u: np.ndarray
    ) -> Scene:
        mass = self.config.mass
        return Scene(
            position=np.zeros(2),
            status=status,
            goal=np.full(2, np.nan),  # no goal on the road
            obstacles=np.array([[gap, 0.0, CAR_RADIUS, CAR_RADIUS]]),
            trail=np.zeros((1, 2)),
            u_nom=np.array([float(u_nom[0]) / mass, 0.0]),
            u=np.array([float(u[0]) / mass, 0.0]),
        )

    def animation(self, traj: Trajectory, title: str = "", **options: Any) -> Any:
        """An mp4-ready animation of a run on the road (``cbfdocs run adaptive-cruise --save``).

        Parameters
        ----------
        traj : Trajectory
            A run of this preset.
        title : str, optional
            Axes title.

        Returns
        -------
        matplotlib.animation.FuncAnimation
            Drawn by :func:`cbfdocs.viz.animate` with :meth:`scene_at` and the road overlay.
        """
        from ..viz.animation import animate
        from ..viz.road import RoadOverlay

        headway = self.config.required_gap(traj.x[:, 0])

        def overlay(ax: Any, xlim: tuple[float, float], ylim: tuple[float, float]) -> Any:
            road = RoadOverlay(ax, xlim, ylim, legend=False)
            return lambda k: road.update(
                headway[k], SafetyStatus(int(traj.status[k])), traj.x[k, 1]
            )

        return animate(
            traj,
            title=title,
            view=ROAD_VIEW,
            scene=self.scene_at,
            renderer_options={k: v for k, v in self.scene_options.items() if k != "legend"},
            overlay=overlay,
        )

    def window_overlay(self, ax: Any, xlim: tuple[float, float], ylim: tuple[float, float]) -> Any:
        """The lane and the status-coloured headway region of the window.

        Parameters
        ----------
        ax : matplotlib.axes.Axes
            The scene's axes.
        xlim, ylim : tuple of float
            View limits (m).

        Returns
        -------
        RoadOverlay
            Updated by the window with ``show_scenario(self)``.
        """
        from ..viz.road import RoadOverlay

        return RoadOverlay(ax, xlim, ylim)

    def readouts(self) -> dict[str, str]:
        """Live values for the window: status, speed, gap, barrier, true and learned
        resistance (the learned one is :math:`-m\\Phi(v)`, whatever model the filter uses)."""
        cfg = self.config
        last = self.last or self.final_record()
        v, z = (float(value) for value in self.x)
        learned = -cfg.mass * float(self.net.value(self.x[:1])[0])
        return {
            "status": last.status.label,
            "speed v": f"{v:.2f} m/s",
            "gap z": f"{z:.1f} m",
            "barrier h": f"{cfg.barrier_value(v, z)[0]:+.2f} m",
            "resistance F_r": f"{float(cfg.resistance(v)):.1f} N",
            "learned −mΦ(v)": f"{learned:.1f} N",
            "time": f"{self.t:.1f} s",
        }

    def warnings(self) -> list[str]:
        """Settings that are valid but undo part of a guarantee, one sentence each.

        Returns
        -------
        list of str
            The class-K gain against the step, a start inside the headway, and speeds outside
            the operating range on which the bounds of the resistance hold.
        """
        cfg = self.config
        out = super().warnings()
        h0, _ = cfg.barrier_value(cfg.v0, cfg.z0)
        if h0 < 0:
            out.append(
                f"the start violates the {cfg.barrier} barrier: h(0) = {h0:.3g} m < 0 "
                f"(the gap z0 = {cfg.z0:g} m is short of {cfg.required_gap(cfg.v0):.3g} m); "
                "the filter only lets h recover"
            )
        margin = cfg.compatibility_margin()
        if cfg.barrier == "braking" and margin < 0:
            out.append(
                f"the sampling allowance {cfg.sampling_allowance():.3g} m/s exceeds what full "
                f"braking gives, T_h c g (1 - brake_fraction) = "
                f"{margin + cfg.sampling_allowance():.3g} m/s: the QP may be infeasible at "
                "safe states (a smaller dt or brake_fraction restores it)"
            )
        if cfg.barrier == "headway":
            closing = cfg.headway * cfg.force_limit * GRAVITY - cfg.sampling_allowance()
            out.append(
                f"barrier=headway ignores the force bound: at h = 0 it asks for more than "
                f"{cfg.force_limit:g} g of braking once the car closes in faster than "
                f"{closing:.3g} m/s, and the QP turns infeasible"
            )
        for key in ("v0", "v_desired", "v_lead"):
            value = float(getattr(cfg, key))
            if value > cfg.v_max:
                out.append(
                    f"{key}={value:g} m/s > v_max = {cfg.v_max:g} m/s: the bounds of the "
                    "resistance the filter uses hold only up to v_max"
                )
        return out

    # --------------------------------------------------------------------------- metrics

    def metrics(self, traj: Trajectory) -> dict[str, Any]:
        """The cruise control run's numbers (the ``cbfdocs run adaptive-cruise`` report).

        Parameters
        ----------
        traj : Trajectory
            A run of this preset.

        Returns
        -------
        dict
            ``filter``, ``min_h`` (the headway barrier, m), ``violations``,
            ``infeasible_steps`` (status infeasible), ``qp_infeasible_steps`` (every step whose
            QP had no solution), ``stopped`` (``"duration"``: the run reached its ``duration``;
            ``"steps"``: the largest number of steps came first), ``duration`` (the time run,
            s), ``min_gap`` (m), ``min_time_headway`` (:math:`\\min z/v`, s;
            None if the car never moves), ``final_speed``, ``min_speed`` and ``max_speed``
            (m/s: the speed range the run used) and ``in_operating_range`` (whether it lies
            in :math:`[0, v_{\\max}]`, where the bounds hold), ``initial_approximation_error``
            and ``final_approximation_error`` (m/s²), ``estimator_bound_violations``,
            ``mean_modification`` (N).
        """
        cfg = self.config
        v, z = traj.x[:, 0], traj.x[:, 1]
        ex = traj.extras
        with np.errstate(divide="ignore"):
            headway = np.where(v > 0, z / np.maximum(v, 1e-12), math.inf)
        return {
            "filter": cfg.filter,
            "min_h": float(np.min(traj.h)),
            "violations": int(np.sum(traj.h[:, 0] < -traj.h_tol[:, 0])),
            "infeasible_steps": int(np.sum(traj.status == SafetyStatus.INFEASIBLE)),
            "qp_infeasible_steps": int(np.sum(~traj.qp_feasible[:-1])),
            "stopped": "duration" if traj.stopped == "goal" else traj.stopped,
            "duration": round(float(traj.t[-1]), 9),
            "min_gap": float(np.min(z)),
            "min_time_headway": float(np.min(headway)),
            "final_speed": float(v[-1]),
            "min_speed": float(np.min(v)),
            "max_speed": float(np.max(v)),
            "in_operating_range": bool(np.min(v) >= 0.0 and np.max(v) <= cfg.v_max),
            "initial_approximation_error": float(ex["approx_error"][0]),
            "final_approximation_error": float(ex["approx_error"][-1]),
            "estimator_bound_violations": int(
                np.sum(ex["estimation_error"] > ex["z_bar"] * (1 + 1e-9) + 1e-12)
            ),
            "mean_modification": float(np.mean(traj.modification[:-1])),
        }

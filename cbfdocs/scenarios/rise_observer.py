r"""Demo 3: a 2-D robot with unknown disturbances, a RISE observer and vector-valued CBFs.

The robot moves as :math:`\dot x = u + d(x, t)`, :math:`\|d\| \le \bar d`, under wind, gust
and vortex components that can be switched on and off (:mod:`cbfdocs.disturbances`). A
RISE observer (:class:`cbfdocs.observers.RiseObserver`) estimates :math:`d`; the safety
filter keeps every barrier :math:`B_i = r_i^2 - \|x - o_i\|^2 \le 0` with one robust row per
obstacle,

.. math::

    \nabla B_i^\top u \le -\gamma_i(x) - \chi_i(x),

solved exactly by :func:`cbfdocs.qp.project` together with the box
:math:`\|u\|_\infty \le u_{\max}`. The margin :math:`\chi_i` is zero (``filter="unaware"``:
the disturbance is ignored), :math:`\bar d\|\nabla B_i\|` (``"worst-case"``) or the
observer-aided :math:`\min\{\bar d\|\nabla B_i\|, \nabla B_i^\top\hat d +
\tilde d_{UB}\|\nabla B_i\|\}` (``"observer"``). Trajectories record
:math:`h_i = -B_i \ge 0`, so the demo-1 violation tolerance and metrics apply unchanged.

Time is sampled: the input is held for a control step :math:`\Delta t`, during which the
plant and the observer advance together on ``n_sub`` Euler substeps of
:math:`\Delta t / n_{sub}`, the true disturbance acting on every substep. See
:doc:`/theory/rise_observer`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..barriers import CircleObstacles
from ..disturbances import ConstantWind, DisturbanceField, SinusoidalGust, Vortex
from ..dynamics import SingleIntegrator
from ..errors import check_finite_array, check_int
from ..observers import (
    FILTER_KINDS,
    GAMMA_FORMS,
    FilterKind,
    GammaForm,
    RiseGains,
    RiseObserver,
    disturbance_margin,
    robust_cbf_constraints,
    sampling_residual,
)
from ..params import (
    NON_NEGATIVE,
    POSITIVE,
    Interval,
    Schedule,
    check_settings,
    document_fields,
    schedule_state,
    setting,
)
from ..qp import project
from ..sim import StepRecord, Trajectory, common_metrics, simulate
from .base import (
    ObstacleCourse,
    check_start_clear,
    goal_setting,
    obstacles_setting,
    start_setting,
)

__all__ = [
    "DISTURBANCE_NAMES",
    "RiseObserverConfig",
    "RiseObserverScenario",
    "simulate_with_switches",
    "switch_settings",
]

#: The switchable disturbance components, in the order of recorded masks.
DISTURBANCE_NAMES: tuple[str, ...] = ("wind", "gust", "vortex")

DEFAULT_OBSTACLES: tuple[tuple[float, float, float], ...] = (
    (-2.2, -0.55, 0.7),
    (0.2, 0.75, 0.6),
    (0.6, -1.25, 0.55),
    (2.6, -0.2, 0.5),
)

#: Slack weight of the least-violating fallback used when the hard QP is infeasible.
FALLBACK_RHO = 1e6
_GAIN_KEYS = frozenset({"alpha", "k_d", "beta"})
_DISTURBANCE_KEYS = frozenset(
    {
        "d_bar",
        "d_max",
        *DISTURBANCE_NAMES,
        "wind_speed",
        "wind_angle",
        "gust_amplitude",
        "gust_period",
        "gust_angle",
        "vortex_strength",
        "vortex_center",
        "vortex_radius",
    }
)


@document_fields
@dataclass(frozen=True)
class RiseObserverConfig:
    """Parameters of demo 3; the defaults are the gallery page's defaults.

    Every field can be set from the command line with ``--set KEY=VALUE``.
    """

    start: tuple[float, float] = start_setting((-4.5, 0.0))
    goal: tuple[float, float] = goal_setting((4.5, 0.0))
    obstacles: tuple[tuple[float, float, float], ...] = obstacles_setting(DEFAULT_OBSTACLES)
    filter: FilterKind = setting(
        "observer",
        "choice",
        "disturbance margin chi: ignore d, worst case, or observer-aided",
        choices=FILTER_KINDS,
    )
    gamma_form: GammaForm = setting(
        "class-k",
        "choice",
        "gamma_i(x): class-K gamma*B_i, or gamma*max(B_i, 0) (blocks every approach)",
        choices=GAMMA_FORMS,
    )
    # alpha, k_d and beta are checked by RiseGains, the disturbance fields by their classes
    alpha: float = setting(3.0, "float", "observer gain alpha > 1 (1/s)")
    k_d: float = setting(2.0, "float", "observer gain k_d > 0 (1/s)")
    beta: float = setting(1.0, "float", "observer sign-term gain beta > 0 (m/s²)")
    gamma: float = setting(2.0, "float", "CBF gain gamma > 0 (1/s)", valid=POSITIVE)
    d_bar: float = setting(
        0.8,
        "float",
        "the filter's assumed bound on the disturbance's norm, d_bar >= 0 (m/s)",
        valid=NON_NEGATIVE,
    )
    d_max: float | None = setting(
        0.8,
        "float_or_off",
        "largest norm of the true disturbance d_max >= 0, or off: no limit (m/s)",
        valid=NON_NEGATIVE,
    )
    ub_floor: float | None = setting(
        None,
        "float_or_off",
        "allowance added to the error bound in the filter >= 0 (m/s), "
        "or off: automatic beta*(2*sqrt(h/(alpha+k_d)) + dt)",
        valid=NON_NEGATIVE,
    )
    r_safe: float = setting(0.2, "float", "safety margin r_safe >= 0 (m)", valid=NON_NEGATIVE)
    u_max: float = setting(
        1.5, "float", "speed limit per input component, u_max > 0 (m/s)", valid=POSITIVE
    )
    rho: float | None = setting(
        None, "float_or_off", "slack weight rho > 0, or off (hard QP)", valid=POSITIVE
    )
    dt: float = setting(0.05, "float", "control step in (0, 1] (s)", valid=Interval(0, 1, True))
    n_sub: int = setting(
        20, "int", "plant/observer substeps per control step in [1, 1000]", valid=(1, 1000)
    )
    k: float = setting(1.0, "float", "nominal gain k > 0 (1/s)", valid=POSITIVE)
    compensate: bool = setting(True, "onoff", "nominal input cancels the estimate d_hat on/off")
    wind: bool | Schedule = setting(
        True, "schedule", "constant wind on/off, or switch times like on@0,off@6 (s)"
    )
    wind_speed: float = setting(0.5, "float", "wind speed >= 0 (m/s)")
    wind_angle: float = setting(-90.0, "float", "direction the wind blows to (deg, 0 = +x)")
    gust: bool | Schedule = setting(
        False, "schedule", "sinusoidal gust on/off, or switch times like on@3 (s)"
    )
    gust_amplitude: float = setting(0.4, "float", "gust amplitude >= 0 (m/s)")
    gust_period: float = setting(4.0, "float", "gust period > 0 (s)")
    gust_angle: float = setting(90.0, "float", "gust direction (deg)")
    vortex: bool | Schedule = setting(
        False, "schedule", "vortex field on/off, or switch times like on@5,off@9 (s)"
    )
    vortex_strength: float = setting(
        0.5, "float", "vortex peak speed (m/s; > 0 counter-clockwise, < 0 clockwise)"
    )
    vortex_center: tuple[float, float] = setting((0.4, -0.25), "point", "vortex centre x,y (m)")
    vortex_radius: float = setting(1.5, "float", "vortex core radius > 0 (m)")
    noise: float = setting(
        0.0, "float", "std of the observer's position noise >= 0 (m)", valid=NON_NEGATIVE
    )
    seed: int = setting(0, "int", "random seed (measurement noise)", valid=(0, None))
    goal_tol: float = setting(0.05, "float", "goal reached radius > 0 (m)", valid=POSITIVE)

    def __post_init__(self) -> None:
        self.gains()  # alpha > 1, k_d > 0, beta > 0
        check_settings(self)
        self.make_disturbance()  # amplitudes >= 0, period and core radius > 0
        check_start_clear(np.asarray(self.start, dtype=float), self.make_obstacles())

    def gains(self) -> RiseGains:
        """The observer gains (validated)."""
        return RiseGains(self.alpha, self.k_d, self.beta)

    def sampling_allowance(self) -> float:
        r"""The allowance :math:`\epsilon` the filter adds to :math:`\tilde d_{UB}` (m/s).

        ``ub_floor`` if it is set; otherwise
        :math:`\epsilon = \beta\,(2\sqrt{h/(\alpha + k_d)} + \Delta t)`, with
        :math:`h = \Delta t / n_{sub}`: twice the residual of the sampled sign term
        (:func:`cbfdocs.observers.sampling_residual`) plus the change of a disturbance with
        :math:`\|\dot d\| \le \beta` (the working gain rule of the RISE page) over one control
        step, during which the filter holds the estimate of its start.
        """
        if self.ub_floor is not None:
            return self.ub_floor
        h = self.dt / self.n_sub
        return 2.0 * sampling_residual(self.alpha, self.k_d, self.beta, h) + self.beta * self.dt

    def speed_bound(self) -> float:
        r"""Largest speed of the robot, :math:`\sqrt2\,u_{\max} + d_{\max}` (m/s), with the
        filter's :math:`\bar d` in place of :math:`d_{\max}` when the latter is off."""
        return math.sqrt(2.0) * self.u_max + (self.d_bar if self.d_max is None else self.d_max)

    def make_obstacles(self) -> CircleObstacles:
        """The obstacles as a barrier."""
        return CircleObstacles.from_triples(self.obstacles, self.r_safe)

    def make_disturbance(self) -> DisturbanceField:
        """The true disturbance: the three components, the enabled ones, and its size limit
        :math:`d_{\\max}` (independent of the filter's assumed bound :math:`\\bar d`)."""
        components = {
            "wind": ConstantWind(self.wind_speed, self.wind_angle),
            "gust": SinusoidalGust(self.gust_amplitude, self.gust_period, self.gust_angle),
            "vortex": Vortex(self.vortex_strength, self.vortex_center, self.vortex_radius),
        }
        enabled = tuple(n for n in DISTURBANCE_NAMES if schedule_state(getattr(self, n), 0.0))
        return DisturbanceField(components, enabled, self.d_max)  # type: ignore[arg-type]


class RiseObserverScenario(ObstacleCourse):
    """The stepping object of demo 3 (used by the gallery, CLI, window and tests).

    Parameters
    ----------
    config : RiseObserverConfig, optional
        Parameters; defaults are the page's.

    Examples
    --------
    >>> from cbfdocs.scenarios.rise_observer import RiseObserverScenario
    >>> from cbfdocs.sim import simulate
    >>> robot = RiseObserverScenario()
    >>> traj = simulate(robot, steps=300)
    >>> robot.metrics(traj)["violations"]
    0
    """

    name = "rise-observer"
    #: Names of the switchable disturbances (``toggle_disturbance`` takes one).
    disturbance_names = DISTURBANCE_NAMES
    robot_draggable = True  # the window drags the robot (set_position)
    class_k_gains = ("gamma",)
    system = SingleIntegrator(2)  # the nominal model; the disturbance is unknown to it

    def __init__(self, config: RiseObserverConfig | None = None) -> None:
        self.config = config or RiseObserverConfig()
        self.reset()

    # ------------------------------------------------------------------ state and set-up

    @property
    def dt(self) -> float:
        """Control step (s)."""
        return self.config.dt

    def reset(self) -> None:
        """Back to the start: goal, obstacles, disturbances and a fresh observer."""
        cfg = self.config
        self.x = np.asarray(cfg.start, dtype=float).copy()
        self.goal = np.asarray(cfg.goal, dtype=float).copy()
        self.obstacles = cfg.make_obstacles()
        self.disturbance = cfg.make_disturbance()
        self.observer = RiseObserver(cfg.gains(), self.x)
        self.t = 0.0
        self.trail: list[np.ndarray] = [self.x.copy()]
        self._rng = np.random.default_rng(cfg.seed)
        self.last: StepRecord | None = None

    def set_position(self, position: Any) -> None:
        """Drag the robot to ``position``; the observer follows and its bound restarts.

        Parameters
        ----------
        position : array_like, shape (2,)
            New position (m). It may lie inside an obstacle: that is reported by the status
            of the next step, not raised.
        """
        new = check_finite_array("position", position, (2,)).copy()
        self.observer.reposition(new - self.x)
        self.observer.restart_bound()  # a spatial disturbance may jump with the position
        self.x = new
        self.trail = [new.copy()]

    def set_params(self, **changes: Any) -> None:
        """Change parameters while running (validated like the configuration).

        The state, goal, obstacles and the observer's estimate are kept. A change of a gain,
        of :math:`\\bar d` or of a disturbance restarts the clock of the error bound
        :math:`\\tilde d_{UB}`: its theorem assumes gains and a smooth disturbance that stay
        as they are from the (re)start on.

        Parameters
        ----------
        **changes
            Field names of :class:`RiseObserverConfig` and their new values.
        """
        super().set_params(**changes)
        keys = set(changes)
        if keys & _GAIN_KEYS:
            self.observer.set_gains(self.config.gains(), self.x)
        if keys & _DISTURBANCE_KEYS:
            self.disturbance = self.config.make_disturbance()
            self._apply_schedules()  # switch schedules: the state at the current time
        if keys & (_GAIN_KEYS | _DISTURBANCE_KEYS):
            self.observer.restart_bound()

    def window_overlay(self, ax: Any, xlim: tuple[float, float], ylim: tuple[float, float]) -> Any:
        """The extra drawing of the interactive window: the field and the estimate arrow.

        Parameters
        ----------
        ax : matplotlib.axes.Axes
            The scene's axes.
        xlim, ylim : tuple of float
            View limits (m).

        Returns
        -------
        DisturbanceOverlay
            Updated by the window with ``show_scenario(self)``.
        """
        from ..viz.fields import DisturbanceOverlay

        return DisturbanceOverlay(ax, xlim, ylim)

    def animation(self, traj: Trajectory, **options: Any) -> Any:
        """The run as an animation with the disturbance field and estimate drawn, as in the
        window (used by ``cbfdocs run rise-observer --save``).

        Parameters
        ----------
        traj : Trajectory
            A run of this scenario.
        **options
            Passed to :func:`cbfdocs.viz.animate` (``title``, ``max_frames``, ...).

        Returns
        -------
        matplotlib.animation.FuncAnimation
            The animation.
        """
        from ..viz.fields import animate_disturbed

        return animate_disturbed(traj, self.config.make_disturbance(), **options)

    def toggle_disturbance(self, name: str) -> bool:
        """Switch a disturbance on or off (for the window's buttons).

        Parameters
        ----------
        name : str
            One of :attr:`disturbance_names`.

        Returns
        -------
        bool
            Whether it is on now.
        """
        on = not self.disturbance_enabled(name)
        self.set_params(**{name: on})
        return on

    def disturbance_enabled(self, name: str) -> bool:
        """Whether disturbance ``name`` is on.

        Parameters
        ----------
        name : str
            One of :attr:`disturbance_names`.

        Returns
        -------
        bool
            True if it is on.
        """
        return self.disturbance.is_enabled(name)

    # --------------------------------------------------------------------------- control

    def nominal(self, x: np.ndarray, d_hat: np.ndarray) -> np.ndarray:
        """Go-to-goal input :math:`k(x_g - x) - \\hat d` (without :math:`\\hat d` if
        ``compensate`` is off), saturated to norm ``u_max``.

        Parameters
        ----------
        x : numpy.ndarray, shape (2,)
            Position.
        d_hat : numpy.ndarray, shape (2,)
            Disturbance estimate.

        Returns
        -------
        numpy.ndarray, shape (2,)
            The nominal input (m/s).
        """
        u = self.config.k * (self.goal - x)
        if self.config.compensate:
            u = u - d_hat
        speed = float(np.linalg.norm(u))
        if speed > self.config.u_max:
            u = u * (self.config.u_max / speed)
        return u

    def constraints(
        self, x: np.ndarray, d_hat: np.ndarray, d_tilde_ub: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The rows ``A u >= b`` of the configured filter at ``x``, one per obstacle.

        Parameters
        ----------
        x : numpy.ndarray, shape (2,)
            Position.
        d_hat : numpy.ndarray, shape (2,)
            Disturbance estimate.
        d_tilde_ub : float
            Bound on the estimation error used by the filter (m/s).

        Returns
        -------
        A, b : numpy.ndarray
            The rows.
        B : numpy.ndarray, shape (m,)
            Barrier values :math:`B_i(x)` (:math:`\\le 0` safe).
        chi : numpy.ndarray, shape (m,)
            Margins :math:`\\chi_i`.
        """
        cfg = self.config
        B = -self.obstacles.value(x)
        grad_B = -self.obstacles.gradient(x)
        chi = disturbance_margin(grad_B, d_hat, cfg.d_bar, d_tilde_ub, cfg.filter)
        A, b = robust_cbf_constraints(B, grad_B, chi, cfg.gamma, cfg.gamma_form)
        return A, b, B, chi

    def filter(
        self, u_nom: np.ndarray, A: np.ndarray, b: np.ndarray
    ) -> tuple[np.ndarray, bool, float, int]:
        """The exact QP with the box; the least-violating input when it is infeasible.

        Parameters
        ----------
        u_nom : numpy.ndarray, shape (2,)
            Nominal input.
        A, b : numpy.ndarray
            Rows from :meth:`constraints`.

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
        if not feasible:  # no input meets every row: come as close as the box allows
            res = project(u_nom, A, b, lower=-cfg.u_max, upper=cfg.u_max, rho=FALLBACK_RHO)
        delta = 0.0 if res.delta is None else float(res.delta)
        return np.asarray(res.u), feasible, delta, int(np.sum(res.active_mask))

    def step(self) -> StepRecord:
        """Estimate, filter, then advance plant and observer through one control step.

        Disturbances with switch times (``wind=on@0,off@6``) switch at the first step that
        starts at or after each time, with the same effect as the window's buttons.
        """
        self._apply_schedules()
        cfg = self.config
        x = self.x
        d_hat = self.observer.estimate(self._measure(x))
        bound = self.observer.error_bound(cfg.d_bar)
        u_nom = self.nominal(x, d_hat)
        A, b, B, _ = self.constraints(x, d_hat, bound + cfg.sampling_allowance())
        u, feasible, delta, n_active = self.filter(u_nom, A, b)
        record = self._record(x, u_nom, u, -B, d_hat, bound, feasible, delta, n_active)
        self._advance(u)
        self.trail.append(self.x.copy())
        self.last = record
        return record

    def _apply_schedules(self) -> None:
        """Switch each disturbance to the state its setting asks for at the current time.

        A switch restarts the clock of the error bound, as a toggle of the window does (a
        heuristic: a real disturbance does not announce its changes; see the theory page).
        """
        for name in DISTURBANCE_NAMES:
            wanted = schedule_state(getattr(self.config, name), self.t)
            if wanted != self.disturbance.is_enabled(name):
                self.disturbance = self.disturbance.with_enabled(name, wanted)
                self.observer.restart_bound()

    def _advance(self, u: np.ndarray) -> None:
        """Hold ``u`` for one control step: plant and observer on ``n_sub`` Euler substeps."""
        cfg = self.config
        h = cfg.dt / cfg.n_sub
        x, t = self.x, self.t
        for _ in range(cfg.n_sub):
            self.observer.update(self._measure(x), u, h)
            x = x + h * (u + self.disturbance.value(x, t))
            t += h
        self.x = x
        self.t = self.t + cfg.dt

    def _measure(self, x: np.ndarray) -> np.ndarray:
        """The position the observer sees: ``x`` plus Gaussian noise of std ``noise``."""
        noise = self.config.noise
        return x + self._rng.normal(0.0, noise, 2) if noise > 0 else x

    def final_record(self) -> StepRecord:
        """The current state, with zero inputs (closes a trajectory)."""
        zero = np.zeros(2)
        d_hat = self.observer.estimate(self._measure(self.x))
        bound = self.observer.error_bound(self.config.d_bar)
        h = self.obstacles.value(self.x)
        return self._record(self.x, zero, zero, h, d_hat, bound, True, 0.0, 0)

    def _record(
        self,
        x: np.ndarray,
        u_nom: np.ndarray,
        u: np.ndarray,
        h: np.ndarray,
        d_hat: np.ndarray,
        bound: float,
        feasible: bool,
        delta: float,
        n_active: int,
    ) -> StepRecord:
        d = self.disturbance.value(x, self.t)
        return self.make_record(
            x,
            u_nom,
            u,
            h,
            feasible,
            delta=delta,
            n_active=n_active,
            extras={
                "d": d,
                "d_hat": d_hat.copy(),
                "d_tilde": float(np.linalg.norm(d - d_hat)),
                "bound": bound,
                "bound_used": bound + self.config.sampling_allowance(),
                "d_bar": self.config.d_bar,
                "d_max": math.inf if self.config.d_max is None else self.config.d_max,
                "enabled": self.disturbance.enabled_mask(),
            },
        )

    # --------------------------------------------------------------------- drawing, window

    def readouts(self) -> dict[str, str]:
        """Live values of CBF Lab's five metrics (plus the error bound), for the window."""
        last = self.last or self.final_record()
        d_hat, d = last.extras["d_hat"], last.extras["d"]
        on = [name for name in DISTURBANCE_NAMES if self.disturbance_enabled(name)]
        return {
            "safety status": last.status.label,
            "‖d̂‖ estimate": f"{float(np.linalg.norm(d_hat)):.3f} m/s",
            "‖d‖ actual": f"{float(np.linalg.norm(d)):.3f} m/s",
            "CBF active": "yes" if last.n_active else "no",
            "active constraints": str(last.n_active),
            "‖d̃‖ / bound": f"{last.extras['d_tilde']:.3f} / {last.extras['bound']:.3f} m/s",
            "disturbances on": ", ".join(on) or "none",
        }

    # --------------------------------------------------------------------------- metrics

    def metrics(self, traj: Trajectory) -> dict[str, Any]:
        """Demo-1 metrics plus the observer's: estimation error and the bound measured.

        Parameters
        ----------
        traj : Trajectory
            A run of this scenario.

        Returns
        -------
        dict
            :func:`cbfdocs.sim.common_metrics` plus ``filter``, ``gamma_form``,
            ``decay_rate`` (:math:`\\lambda`), ``final_estimation_error``,
            ``max_estimation_error``, ``late_estimation_error`` (largest
            :math:`\\|\\tilde d\\|` over the last quarter of the run), ``settling_time`` (from
            when on :math:`\\|\\tilde d\\| \\le 0.1\\,\\bar d`, or None), ``bound_violations``
            (rows where :math:`\\|\\tilde d\\| > 2\\bar d e^{-\\lambda t}`, the stated bound,
            restarted at every change of a gain or disturbance), ``first_bound_violation``
            (its time, or None), ``filter_bound_violations`` (rows above the bound plus
            the sampling allowance, the bound the filter used), ``sampling_allowance``,
            ``rate_bound`` (a bound on :math:`\\|\\dot d\\|` of the disturbance at the end of
            the run, for speeds up to :meth:`RiseObserverConfig.speed_bound`),
            ``beta_dominates_rate`` (whether :math:`\\beta` is above it, the page's working
            gain rule; the analysis also involves :math:`\\ddot d`) and ``cbf_active_steps``.
        """
        cfg = self.config
        out = common_metrics(traj, cfg.goal_tol)
        rate = self.disturbance.rate_bound(cfg.speed_bound())
        err = traj.extras["d_tilde"]
        above = np.flatnonzero(err > traj.extras["bound"])
        late = err[-max(1, len(err) // 4) :]
        settled = err <= 0.1 * traj.extras["d_bar"]
        unsettled = np.flatnonzero(~settled)
        if not settled[-1]:
            settling_time = None
        else:
            settling_time = float(traj.t[unsettled[-1] + 1]) if unsettled.size else 0.0
        out.update(
            filter=cfg.filter,
            gamma_form=cfg.gamma_form,
            decay_rate=cfg.gains().decay_rate,
            final_estimation_error=float(err[-1]),
            max_estimation_error=float(err.max()),
            late_estimation_error=float(late.max()),
            settling_time=settling_time,
            bound_violations=int(above.size),
            first_bound_violation=float(traj.t[above[0]]) if above.size else None,
            filter_bound_violations=int(np.sum(err > traj.extras["bound_used"])),
            sampling_allowance=cfg.sampling_allowance(),
            rate_bound=rate,
            beta_dominates_rate=bool(cfg.beta >= rate),
            cbf_active_steps=int(np.sum(traj.n_active[:-1] > 0)),
        )
        return out


def simulate_with_switches(
    scenario: RiseObserverScenario,
    steps: int,
    switches: dict[float, tuple[str, ...]] | None = None,
    *,
    reset: bool = True,
) -> Trajectory:
    """Run ``steps`` steps, toggling disturbances at given times, as a user of the window would.

    The toggles become switch schedules of the configuration (the same as ``--set
    wind=on@0,off@6`` on the command line, so :func:`switch_settings` gives the command that
    reproduces the run), and :func:`cbfdocs.sim.simulate` runs them.

    Parameters
    ----------
    scenario : RiseObserverScenario
        The demo; its configuration's disturbance settings are replaced by the schedules.
    steps : int
        Number of steps (>= 1).
    switches : dict of float to tuple of str, optional
        Time (s) to the names of the disturbances toggled at the first step at or after it.
    reset : bool, optional
        Reset the scenario first.

    Returns
    -------
    Trajectory
        ``steps + 1`` rows, as from :func:`cbfdocs.sim.simulate`.
    """
    check_int("steps", steps, 1, 10**9)
    scenario.set_params(**switch_settings(scenario.config, switches or {}))
    return simulate(scenario, steps, reset=reset)


def switch_settings(
    config: RiseObserverConfig, switches: dict[float, tuple[str, ...]]
) -> dict[str, bool | Schedule]:
    """The disturbance settings that make toggles at given times part of a configuration.

    Parameters
    ----------
    config : RiseObserverConfig
        The starting configuration (each disturbance's state at time 0).
    switches : dict of float to tuple of str
        Time (s) to the names of the disturbances toggled then.

    Returns
    -------
    dict
        For each toggled disturbance, its schedule, e.g. ``{"vortex": ((0, False), (5, True))}``.
    """
    out: dict[str, bool | Schedule] = {}
    for name in sorted({n for names in switches.values() for n in names}):
        state = schedule_state(getattr(config, name), 0.0)
        events: list[tuple[float, bool]] = [(0.0, state)]
        for when in sorted(t for t, names in switches.items() if name in names):
            state = not state
            if when <= 0.0:
                events = [(0.0, state)]
            else:
                events.append((float(when), state))
        out[name] = tuple(events)
    return out

r"""Demo 2: a 2-D double integrator with high-order CBFs, acceleration and speed limits.

State :math:`x = (p, v)`, input :math:`u = \dot v`. Each circle barrier
:math:`h_0 = \|p - o\|^2 - r^2` has relative degree 2, so the filter enforces the HOCBF
condition :math:`\dot h_1 + \alpha_2 h_1 \ge 0` with :math:`h_1 = \dot h_0 + \alpha_1 h_0`
(:func:`cbfdocs.filters.hocbf_constraints`), the speed limit :math:`\|v\| \le v_{\max}` as
first-order CBFs on an inscribed polygon, exact at the samples
(:func:`cbfdocs.filters.speed_constraint`), and the acceleration box
:math:`\|u\|_\infty \le u_{\max}` inside the QP, or, as CBF Lab does, by clipping afterwards
(``limits="clip"``, kept to show how it breaks safety). When no input satisfies every row
the status is infeasible and the fallback is maximum braking. See :doc:`/theory/hocbf`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ..barriers import CircleObstacles
from ..dynamics import DoubleIntegrator
from ..errors import InvalidParameterError, shown
from ..filters import SPEED_FACES, hocbf_constraints, speed_constraint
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

__all__ = [
    "DoubleIntegratorConfig",
    "DoubleIntegratorHOCBF",
    "active_hocbf_barrier",
    "max_braking",
]

LimitMode = Literal["qp", "clip"]

DEFAULT_OBSTACLES: tuple[tuple[float, float, float], ...] = (
    (-1.8, 0.25, 0.7),
    (0.6, -0.9, 0.6),
    (2.4, 0.6, 0.5),
)


@document_fields
@dataclass(frozen=True)
class DoubleIntegratorConfig:
    """Parameters of demo 2; the defaults are the gallery page's defaults."""

    start: tuple[float, float] = start_setting((-4.5, 0.0))
    v0: tuple[float, float] = setting((0.0, 0.0), "point", "initial velocity vx,vy (m/s)")
    goal: tuple[float, float] = goal_setting((4.5, 0.3))
    obstacles: tuple[tuple[float, float, float], ...] = obstacles_setting(DEFAULT_OBSTACLES)
    alpha1: float = setting(2.0, "float", "HOCBF gain alpha1 > 0 (1/s)", valid=POSITIVE)
    alpha2: float = setting(2.0, "float", "HOCBF gain alpha2 > 0 (1/s)", valid=POSITIVE)
    u_max: float = setting(
        2.0, "float", "acceleration limit per component > 0 (m/s²)", valid=POSITIVE
    )
    v_max: float = setting(1.5, "float", "speed limit > 0 (m/s)", valid=POSITIVE)
    alpha_v: float = setting(2.0, "float", "speed-CBF gain > 0 (1/s)", valid=POSITIVE)
    r_safe: float = setting(0.2, "float", "safety margin >= 0 (m)", valid=NON_NEGATIVE)
    rho: float | None = setting(
        None, "float_or_off", "slack weight rho > 0, or off (hard QP)", valid=POSITIVE
    )
    dt: float = setting(0.02, "float", "time step in (0, 0.5] (s)", valid=Interval(0, 0.5, True))
    kp: float = setting(1.5, "float", "nominal position gain > 0 (1/s²)", valid=POSITIVE)
    kv: float = setting(2.0, "float", "nominal velocity gain >= 0 (1/s)", valid=NON_NEGATIVE)
    limits: LimitMode = setting(
        "qp", "choice", "acceleration box inside the QP or clipped after", choices=("qp", "clip")
    )
    goal_tol: float = setting(0.05, "float", "goal reached radius > 0 (m)", valid=POSITIVE)

    def __post_init__(self) -> None:
        check_settings(self)
        speed = float(np.linalg.norm(self.v0))
        if speed > self.v_max:
            raise InvalidParameterError(
                f"v0={shown(tuple(self.v0))} has speed {speed:.3g} m/s, above "
                f"v_max={self.v_max:g}: the speed limit must hold at the start"
            )
        check_start_clear(np.asarray(self.start, dtype=float), self.make_obstacles())

    def make_obstacles(self) -> CircleObstacles:
        """The obstacles as a barrier."""
        return CircleObstacles.from_triples(self.obstacles, self.r_safe)


def max_braking(v: np.ndarray, u_max: float) -> np.ndarray:
    """The emergency fallback: the largest deceleration along :math:`-v` inside the box.

    Parameters
    ----------
    v : numpy.ndarray, shape (2,)
        Velocity.
    u_max : float
        Acceleration limit per component.

    Returns
    -------
    numpy.ndarray
        :math:`-u_{\\max} v / \\|v\\|_\\infty` (zero at rest).
    """
    peak = float(np.max(np.abs(v)))
    return np.zeros_like(v) if peak == 0.0 else -u_max * v / peak


def active_hocbf_barrier(
    s: np.ndarray, h0_on: float, h1_on: float, alpha1: float, alpha2: float
) -> np.ndarray:
    r"""Closed-form :math:`h_0` while the HOCBF row holds with equality.

    Equality :math:`\dot h_1 = -\alpha_2 h_1` with :math:`\dot h_0 = h_1 - \alpha_1 h_0` is
    the linear ODE :math:`\ddot h_0 + (\alpha_1 + \alpha_2)\dot h_0 + \alpha_1\alpha_2 h_0 = 0`,
    so, with :math:`s` the time since the row became active,

    .. math::

        h_1(s) = h_1^{on} e^{-\alpha_2 s}, \qquad
        h_0(s) = h_0^{on} e^{-\alpha_1 s}
        + h_1^{on}\,\frac{e^{-\alpha_2 s} - e^{-\alpha_1 s}}{\alpha_1 - \alpha_2}

    (for :math:`\alpha_1 = \alpha_2 = \alpha`: :math:`h_0 = (h_0^{on} + h_1^{on} s)e^{-\alpha s}`).
    With :math:`h_0^{on}, h_1^{on} \ge 0` it never reaches zero: the robot approaches the
    boundary asymptotically. This is the 1-D head-on case of the gallery page, where one input
    component can hold the row with equality.

    Parameters
    ----------
    s : numpy.ndarray
        Times since the row became active (s >= 0).
    h0_on, h1_on : float
        :math:`h_0` and :math:`h_1` when it became active.
    alpha1, alpha2 : float
        The HOCBF gains.

    Returns
    -------
    numpy.ndarray
        :math:`h_0(s)`.
    """
    s = np.asarray(s, dtype=float)
    if np.isclose(alpha1, alpha2):
        return (h0_on + h1_on * s) * np.exp(-alpha1 * s)
    return h0_on * np.exp(-alpha1 * s) + h1_on * (np.exp(-alpha2 * s) - np.exp(-alpha1 * s)) / (
        alpha1 - alpha2
    )


class DoubleIntegratorHOCBF(ObstacleCourse):
    """The stepping object of demo 2 (used by the gallery, CLI, window and tests).

    Parameters
    ----------
    config : DoubleIntegratorConfig, optional
        Parameters; defaults are the page's.
    """

    name = "double-integrator"
    class_k_gains = ("alpha1", "alpha2", "alpha_v")
    system = DoubleIntegrator(2)

    def __init__(self, config: DoubleIntegratorConfig | None = None) -> None:
        self.config = config or DoubleIntegratorConfig()
        self.reset()

    @property
    def dt(self) -> float:
        """Step length (s)."""
        return self.config.dt

    @property
    def velocity(self) -> np.ndarray:
        """Current velocity (drawn as the cyan arrow)."""
        return self.x[2:].copy()

    @property
    def position(self) -> np.ndarray:
        """Current position."""
        return self.x[:2]

    def reset(self) -> None:
        """Back to the start."""
        cfg = self.config
        self.x = np.concatenate([np.asarray(cfg.start, float), np.asarray(cfg.v0, float)])
        self.goal = np.asarray(cfg.goal, dtype=float).copy()
        self.obstacles = cfg.make_obstacles()
        self.t = 0.0
        self.trail: list[np.ndarray] = [self.x[:2].copy()]
        self.last: StepRecord | None = None

    def nominal(self, x: np.ndarray) -> np.ndarray:
        """PD go-to-goal acceleration :math:`k_p(x_g - p) - k_v v`, saturated to ``u_max``."""
        p, v = x[:2], x[2:]
        u = self.config.kp * (self.goal - p) - self.config.kv * v
        norm = float(np.linalg.norm(u))
        return u * (self.config.u_max / norm) if norm > self.config.u_max else u

    def constraints(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """All rows ``A u >= b`` at ``x``: one HOCBF row per obstacle, then the speed rows.

        Returns
        -------
        A, b : numpy.ndarray
            The rows.
        h0, h1 : numpy.ndarray
            Barrier values per obstacle.
        """
        cfg = self.config
        p, v = x[:2], x[2:]
        obs = self.obstacles
        h0 = obs.value(p)
        A, b, h1 = hocbf_constraints(
            h0, obs.gradient(p), obs.hessian(p), v, cfg.alpha1, cfg.alpha2
        )
        box = cfg.u_max if cfg.limits == "qp" else None
        A_v, b_v = speed_constraint(v, cfg.v_max, cfg.alpha_v, u_max=box)
        return np.vstack([A, A_v]), np.concatenate([b, b_v]), h0, h1

    def warnings(self) -> list[str]:
        """The base warnings, plus a start that breaks a high-order barrier or the speed rows.

        Returns
        -------
        list of str
            One line per warning.
        """
        out = super().warnings()
        cfg = self.config
        x0 = np.concatenate([np.asarray(cfg.start, float), np.asarray(cfg.v0, float)])
        _, _, _, h1 = self.constraints(x0)
        for i in np.flatnonzero(h1 < 0):
            out.append(
                f"the start breaks obstacle {int(i)}'s high-order barrier: h1(x0) = "
                f"{h1[i]:.3g} < 0, so the HOCBF guarantee does not cover this run (slow the "
                f"approach, or raise alpha1 to at least {self._alpha1_for(x0, int(i)):.3g})"
            )
        reachable = cfg.v_max * np.cos(np.pi / SPEED_FACES)
        speed = float(np.linalg.norm(x0[2:]))
        if speed > reachable:
            out.append(
                f"v0 has speed {speed:.3g} m/s, outside the speed polygon (inscribed radius "
                f"{reachable:.3g} m/s): the first steps must brake"
            )
        return out

    def _alpha1_for(self, x0: np.ndarray, i: int) -> float:
        """The smallest alpha1 with h1(x0) >= 0 for obstacle ``i``: -h0_dot / h0."""
        p, v = x0[:2], x0[2:]
        h0 = float(self.obstacles.value(p)[i])
        h0_dot = float(self.obstacles.gradient(p)[i] @ v)
        return -h0_dot / h0 if h0 > 0 else float("inf")

    def filter(self, x: np.ndarray, u_nom: np.ndarray) -> tuple[np.ndarray, bool, float, int]:
        """The safe acceleration at ``x``: exact QP, box in the QP or clipped afterwards.

        Returns
        -------
        u : numpy.ndarray
            Input to apply (maximum braking when infeasible).
        feasible : bool
            Whether the QP had a solution.
        delta : float
            Slack used.
        n_active : int
            Active barrier rows.
        """
        cfg = self.config
        A, b, _, _ = self.constraints(x)
        box = cfg.u_max if cfg.limits == "qp" else np.inf
        res = project(u_nom, A, b, lower=-box, upper=box, rho=cfg.rho)
        if not bool(res.feasible):
            return max_braking(x[2:], cfg.u_max), False, 0.0, 0
        u = np.asarray(res.u)
        if cfg.limits == "clip":
            u = np.clip(u, -cfg.u_max, cfg.u_max)
        delta = 0.0 if res.delta is None else float(res.delta)
        return u, True, delta, int(np.sum(res.active_mask))

    def step(self) -> StepRecord:
        """Filter the nominal acceleration, apply it for one step and describe the step."""
        x = self.x
        u_nom = self.nominal(x)
        u, feasible, delta, n_active = self.filter(x, u_nom)
        record = self._record(x, u_nom, u, feasible, delta, n_active)
        self.x = self.system.step(x, u, self.config.dt)
        self.t += self.config.dt
        self.trail.append(self.x[:2].copy())
        self.last = record
        return record

    def final_record(self) -> StepRecord:
        """The current state, with zero inputs (closes a trajectory)."""
        zero = np.zeros(2)
        return self._record(self.x, zero, zero, True, 0.0, 0)

    def _record(
        self,
        x: np.ndarray,
        u_nom: np.ndarray,
        u: np.ndarray,
        feasible: bool,
        delta: float,
        n_active: int,
    ) -> StepRecord:
        _, _, h0, h1 = self.constraints(x)
        return self.make_record(
            x,
            u_nom,
            u,
            h0,
            feasible,
            delta=delta,
            n_active=n_active,
            extras={"h1": h1, "speed": float(np.linalg.norm(x[2:]))},
        )

    def readouts(self) -> dict[str, str]:
        """Live values for the window: h0, h1, speed, acceleration, status."""
        last = self.last or self.final_record()
        _, _, h0, h1 = self.constraints(self.x)
        return {
            "min h0 (position)": f"{float(h0.min()) if h0.size else float('inf'):+.3f} m²",
            "min h1 (velocity)": f"{float(h1.min()) if h1.size else float('inf'):+.3f} m²/s",
            "speed": f"{float(np.linalg.norm(self.x[2:])):.3f} m/s",
            "‖u‖∞": f"{float(np.max(np.abs(last.u))):.3f} m/s²",
            "status": last.status.label,
        }

    def metrics(self, traj: Trajectory) -> dict[str, Any]:
        """Demo-1 metrics plus ``min_h0``, ``min_h1``, ``max_speed``, ``max_accel``."""
        out = common_metrics(traj, self.config.goal_tol)
        h1 = traj.extras["h1"]
        out["min_h0"] = out["min_h"]
        out["min_h1"] = float(np.nanmin(h1)) if h1.size else None
        out["max_speed"] = float(np.max(traj.extras["speed"]))
        out["max_accel"] = float(np.max(np.abs(traj.u[:-1]))) if len(traj) > 1 else 0.0
        return out

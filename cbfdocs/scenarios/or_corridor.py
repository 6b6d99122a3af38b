r"""Demo 6: the OR-Boolean corridor, a wall crossed through any one of its gates.

A single integrator :math:`\dot x = u` crosses a wall :math:`x = x_w` that is safe to cross
only through a gate. Safety is an OR: at least :math:`\varepsilon` from the wall, *or* level
with one of the gates. With the smooth components of
:class:`~cbfdocs.barriers.WallWithGates` and :math:`H = \mathrm{diag}(h_0, h_1, \dots, h_k)`,
the safe set is :math:`\lambda_{\max}(H) = \max_i h_i \ge 0`, and four filters compete:

``mcbf``
    the indefinite matrix CBF condition (:func:`cbfdocs.matrix.indefinite_condition`),
    solved exactly by :func:`cbfdocs.matrix.lmi_filter` (its LMI is diagonal, so it goes to
    :func:`cbfdocs.qp.project`; ``lmi_solver="sdp"`` sends it to the SDP path instead);
``scalar-max``
    one CBF row on :math:`\max_i h_i` (:func:`cbfdocs.barriers.max_union`), whose gradient
    jumps where the maximiser changes;
``softmax``
    one CBF row on the log-sum-exp under-approximation
    (:func:`cbfdocs.barriers.softmax_union`): smooth, but its safe set is smaller;
``eigen-step``
    CBF Lab's one step along :math:`\nabla_u\lambda_{\min}` of the MCBF LMI
    (:func:`cbfdocs.matrix.eigenstep_filter`), an approximation.

Every filter has the speed box :math:`|u_j| \le u_{\max}` inside its problem (the eigen-step
clips to it). The nominal input is either straight to the goal or the *gate plan*: a
continuous vector field that heads for the mouth of the gate on the shortest path and lines
up with it before it goes through. See :doc:`/theory/matrix_cbf_or`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..barriers import CircleObstacles, WallWithGates, max_union, softmax_union
from ..dynamics import SingleIntegrator
from ..errors import InvalidParameterError, check_finite_array, shown
from ..matrix import (
    AffineMatrix,
    eigenstep_filter,
    indefinite_condition,
    lmi_filter,
    matrix_derivative,
)
from ..params import NON_NEGATIVE, POSITIVE, Interval, check_settings, document_fields, setting
from ..qp import project
from ..sim import StepRecord, Trajectory, common_metrics
from ..status import classify
from ..viz.scene import Scene
from .base import ObstacleCourse, goal_setting, start_setting

__all__ = [
    "FILTERS",
    "MULTIPLICITY_WINDOW",
    "NOMINALS",
    "OrCorridor",
    "OrCorridorConfig",
    "crossings",
    "input_jumps",
    "multiplicity_instants",
    "near_instants",
]

#: The four safety filters compared by the demo.
FILTERS: tuple[str, ...] = ("mcbf", "scalar-max", "softmax", "eigen-step")
#: The two nominal inputs.
NOMINALS: tuple[str, ...] = ("gate-plan", "straight")
#: Half-width (s) of the time window around a multiplicity instant in which input jumps count.
MULTIPLICITY_WINDOW = 0.25
DEFAULT_GATES: tuple[tuple[float, float], ...] = ((-1.7, 0.9), (0.0, 0.7), (1.7, 0.9))
#: Distance (m) beyond the keep-out band at which the gate plan lines up with its gate.
STANDOFF = 0.3
#: Distance (m) past the keep-out band over which the gate plan blends into go-to-goal.
BLEND = 0.6
#: Half-width (m) of the zone around the wall in which a press on a gate grabs it.
GRAB_MARGIN = 0.25


@document_fields
@dataclass(frozen=True)
class OrCorridorConfig:
    """Parameters of demo 6; the defaults are the gallery page's defaults.

    Every field can be set from the command line with ``--set KEY=VALUE``.
    """

    start: tuple[float, float] = start_setting((-4.0, -0.8))
    goal: tuple[float, float] = goal_setting((4.0, 1.0))
    wall_x: float = setting(0.0, "float", "x position of the wall (m)")
    eps: float = setting(
        0.3, "float", "half-width eps > 0 of the keep-out band around the wall (m)", valid=POSITIVE
    )
    gates: tuple[tuple[float, float], ...] = setting(
        DEFAULT_GATES, "gates", "gates y,w;...: centre and width > 0, not overlapping (m)"
    )
    filter: str = setting(
        "mcbf",
        "choice",
        "safety filter: matrix CBF (exact LMI), scalar max, soft-max, CBF Lab's eigen-step",
        choices=FILTERS,
    )
    nominal: str = setting(
        "gate-plan",
        "choice",
        "nominal input: gate plan (continuous field via a gate) or straight to the goal",
        choices=NOMINALS,
    )
    alpha: float = setting(2.0, "float", "CBF gain alpha > 0 (1/s)", valid=POSITIVE)
    c_perp: float = setting(
        1.0, "float", "gain c_perp >= 0 of the non-maximal components (1/s)", valid=NON_NEGATIVE
    )
    kappa: float = setting(30.0, "float", "soft-max sharpness kappa > 0 (1/m²)", valid=POSITIVE)
    u_max: float = setting(
        1.0, "float", "speed limit per input component, u_max > 0 (m/s)", valid=POSITIVE
    )
    k: float = setting(1.0, "float", "nominal gain k > 0 (1/s)", valid=POSITIVE)
    dt: float = setting(0.05, "float", "time step in (0, 0.2] (s)", valid=Interval(0, 0.2, True))
    lmi_solver: str = setting(
        "auto",
        "choice",
        "MCBF filter: diagonal rows through the exact QP (auto) or the SDP",
        choices=("auto", "sdp"),
    )
    goal_tol: float = setting(0.05, "float", "goal reached radius > 0 (m)", valid=POSITIVE)

    def __post_init__(self) -> None:
        check_settings(self)
        corridor = self.make_corridor()
        start = check_finite_array("start", self.start, (2,))
        if float(corridor.value(start).max()) < 0.0:
            raise InvalidParameterError(
                f"start={shown(tuple(self.start))} lies in the wall's keep-out band outside "
                "every gate: "
                f"|x - wall_x| = {abs(start[0] - self.wall_x):.3g} m < eps = {self.eps:g} m; "
                "start further from the wall or level with a gate"
            )

    def make_corridor(self) -> WallWithGates:
        """The wall and its gates as a barrier."""
        return WallWithGates(self.wall_x, self.eps, np.asarray(self.gates, dtype=float))


class OrCorridor(ObstacleCourse):
    """The stepping object of demo 6 (used by the gallery, CLI, window and tests).

    Parameters
    ----------
    config : OrCorridorConfig, optional
        Parameters; defaults are the page's.

    Examples
    --------
    >>> from cbfdocs.scenarios.or_corridor import OrCorridor
    >>> from cbfdocs.sim import simulate
    >>> robot = OrCorridor()
    >>> report = robot.metrics(simulate(robot, steps=300))
    >>> report["violations"], report["gate_used"], report["reached_goal"]
    (0, 2, True)
    """

    name = "or-corridor"
    class_k_gains = ("alpha",)
    system = SingleIntegrator(2)
    #: The window's hint: presses near the wall grab a gate.
    drag_hint = "drag: move a gate"
    obstacles_editable = False  # a wall and its gates: no "Add obstacle" button
    readout_top = 0.59  # below the scene legend, above the filter selector

    def __init__(self, config: OrCorridorConfig | None = None) -> None:
        self.config = config or OrCorridorConfig()
        self.reset()

    # ------------------------------------------------------------------ state and set-up

    @property
    def dt(self) -> float:
        """Step length (s)."""
        return self.config.dt

    def reset(self) -> None:
        """Back to the start, with the configured goal and gates, and a fresh gate plan."""
        cfg = self.config
        self.x = np.asarray(cfg.start, dtype=float).copy()
        self.goal = np.asarray(cfg.goal, dtype=float).copy()
        self.corridor = cfg.make_corridor()
        self.obstacles = CircleObstacles.from_triples(())  # no circles here; see handle_at
        self.t = 0.0
        self.trail: list[np.ndarray] = [self.x.copy()]
        self.last: StepRecord | None = None
        self.replan()

    def replan(self) -> None:
        """Choose the gate of the plan: none if the robot is on the goal's side of the wall,
        else the gate on the shortest path (robot, mouth, through the gate, goal)."""
        self.plan = self._shortest_gate()

    def _goal_side(self) -> float:
        return 1.0 if self.goal[0] >= self.corridor.wall_x else -1.0

    def _shortest_gate(self) -> int | None:
        side = self._goal_side()
        gates = self.corridor.gates
        if side * (self.x[0] - self.corridor.wall_x) > 0 or not len(gates):
            return None
        d = self.corridor.eps + STANDOFF
        mouth_in = np.column_stack(
            [np.full(len(gates), self.corridor.wall_x - side * d), gates[:, 0]]
        )
        mouth_out = mouth_in + np.array([2 * side * d, 0.0])
        length = np.linalg.norm(mouth_in - self.x, axis=1) + np.linalg.norm(
            self.goal - mouth_out, axis=1
        )
        return int(np.argmin(length))

    def set_goal(self, goal: Any) -> None:
        """Move the goal (either side of the wall) and plan the crossing again.

        Parameters
        ----------
        goal : array_like, shape (2,)
            New goal (m).
        """
        super().set_goal(goal)
        self.replan()

    def set_params(self, **changes: Any) -> None:
        """Change parameters while running (validated like the configuration).

        The state, goal and the gates' current positions are kept; a new ``eps`` applies to
        them, new ``gates`` or ``wall_x`` replace them.

        Parameters
        ----------
        **changes
            Field names of :class:`OrCorridorConfig` and their new values.
        """
        self.config = dataclasses.replace(self.config, **changes)
        if {"gates", "wall_x"} & set(changes):
            self.corridor = self.config.make_corridor()
        elif "eps" in changes:
            self.corridor = self.corridor.with_eps(self.config.eps)
        self.replan()

    # --------------------------------------------------------------------- gates, window

    def handle_at(self, x: float, y: float) -> int | None:
        """The gate (0-based row of ``gates``) whose opening is under a point, or None.

        Parameters
        ----------
        x, y : float
            The point (m).

        Returns
        -------
        int or None
            The gate a press at the point grabs.
        """
        gates = self.corridor.gates
        if abs(x - self.corridor.wall_x) > self.corridor.eps + GRAB_MARGIN:
            return None
        inside = np.flatnonzero(np.abs(y - gates[:, 0]) <= gates[:, 1] / 2)
        return int(inside[0]) if inside.size else None

    def move_obstacle(self, index: int, center: Any) -> None:
        """Drag gate ``index`` along the wall to the height of ``center``.

        The gate stops where it would overlap a neighbour; the plan is made again.

        Parameters
        ----------
        index : int
            Gate (0-based row of ``gates``).
        center : array_like, shape (2,)
            Where the pointer is (m); only its height counts.
        """
        gates = self.corridor.gates
        if not 0 <= index < len(gates):
            raise InvalidParameterError(
                f"gate index {index} is out of range: must be in [0, {len(gates) - 1}]"
            )
        y = float(check_finite_array("center", center, (2,))[1])
        low, high = -np.inf, np.inf
        for j, (y_j, w_j) in enumerate(gates):
            room = (w_j + gates[index, 1]) / 2
            if j != index and y_j <= gates[index, 0]:
                low = max(low, y_j + room)
            elif j != index:
                high = min(high, y_j - room)
        self.corridor = self.corridor.moved(index, float(np.clip(y, low, high)))
        self.replan()

    def add_obstacle(self, center: Any, radius: float) -> None:
        """This demo has a fixed set of gates and no obstacles to add.

        Parameters
        ----------
        center : array_like, shape (2,)
            Unused.
        radius : float
            Unused.

        Raises
        ------
        InvalidParameterError
            Always, saying how to change the gates instead.
        """
        raise InvalidParameterError(
            "or-corridor has no obstacles to add: drag a gate, or set the gates with "
            "--set gates=y,w;y,w;..."
        )

    def window_overlay(self, ax: Any, xlim: tuple[float, float], ylim: tuple[float, float]) -> Any:
        """The wall, the keep-out band and the gates, drawn over the scene of the window.

        Parameters
        ----------
        ax : matplotlib.axes.Axes
            The scene's axes.
        xlim, ylim : tuple of float
            View limits (m).

        Returns
        -------
        CorridorOverlay
            Updated by the window with ``show_scenario(self)``.
        """
        from ..viz.corridor import CorridorOverlay

        return CorridorOverlay(ax, xlim, ylim)

    def scene(self) -> Scene:
        """What the renderer draws now, with the wall, the gates and the largest component.

        Returns
        -------
        Scene
            For :class:`~cbfdocs.viz.SceneRenderer` and
            :class:`~cbfdocs.viz.corridor.CorridorOverlay`.
        """
        return dataclasses.replace(
            super().scene(),
            wall=np.array([self.corridor.wall_x, self.corridor.eps]),
            gates=self.corridor.gates.copy(),
            largest_component=int(np.argmax(self.corridor.value(self.x))),
        )

    # --------------------------------------------------------------------------- control

    def nominal(self, x: np.ndarray) -> np.ndarray:
        r"""The nominal input, norm-saturated to ``u_max``: straight to the goal, or the plan.

        The gate plan is continuous in the state. With :math:`s = \pm1` the goal's side,
        :math:`t = s(x - x_w)` the progress across the wall, :math:`e = y - y_g` the offset from
        the planned gate and :math:`W = w_g / 2`,

        .. math::

            v_{gate} = \big(s\,[\chi u_{\max} + (1 - \chi)\,k\,\max(0, -d - t)],\ -k e\big),
            \qquad \chi = \max(0, 1 - e^2 / W^2)^2,

        goes forward only when lined up with the gate and otherwise waits at
        :math:`d = \varepsilon + 0.3` m before the wall; it blends into :math:`k(x_g - x)` with
        weight :math:`\beta = S((t - \varepsilon)/0.6)` (:math:`S` the smoothstep) once
        through.

        Parameters
        ----------
        x : numpy.ndarray, shape (2,)
            Position.

        Returns
        -------
        numpy.ndarray, shape (2,)
            The nominal input (m/s).
        """
        cfg = self.config
        to_goal = cfg.k * (self.goal - x)
        if cfg.nominal == "straight" or self.plan is None or self.plan >= len(self.corridor.gates):
            return _saturate(to_goal, cfg.u_max)
        side = self._goal_side()
        y_g, width = self.corridor.gates[self.plan]
        t = side * (x[0] - self.corridor.wall_x)
        e = x[1] - y_g
        chi = max(0.0, 1.0 - (e / (width / 2)) ** 2) ** 2
        wait = max(0.0, -(self.corridor.eps + STANDOFF) - t)
        forward = chi * cfg.u_max + (1.0 - chi) * cfg.k * wait
        gate_field = np.array([side * forward, -cfg.k * e])
        beta = _smoothstep((t - self.corridor.eps) / BLEND)
        return _saturate((1.0 - beta) * gate_field + beta * to_goal, cfg.u_max)

    def lmi(self, x: np.ndarray) -> AffineMatrix:
        r"""The indefinite MCBF condition at ``x`` as an LMI in the input.

        :math:`M(u) = \dot H(x, u) + (\alpha + c_\perp)\lambda_{\max}(H) I - c_\perp H \succeq 0`.

        Parameters
        ----------
        x : numpy.ndarray, shape (2,)
            Position.

        Returns
        -------
        AffineMatrix
            Diagonal, one entry per component.
        """
        cfg = self.config
        H_dot = matrix_derivative(
            self.corridor.matrix_jacobian(x), self.system.f(x), self.system.g(x)
        )
        return indefinite_condition(self.corridor.matrix(x), H_dot, cfg.alpha, cfg.c_perp)

    def filter(
        self, x: np.ndarray, u_nom: np.ndarray, lmi: AffineMatrix | None = None
    ) -> tuple[np.ndarray, bool, int]:
        """The configured safety filter; an emergency stop (zero input) when it is infeasible.

        Parameters
        ----------
        x : numpy.ndarray, shape (2,)
            Position.
        u_nom : numpy.ndarray, shape (2,)
            Nominal input.
        lmi : AffineMatrix, optional
            :meth:`lmi` at ``x``, if already built.

        Returns
        -------
        u : numpy.ndarray
            Input to apply.
        feasible : bool
            Whether the filter's problem had a solution.
        n_active : int
            Active constraints (rows with a positive multiplier, or the rank of the LMI's).
        """
        cfg = self.config
        box = cfg.u_max
        lmi = self.lmi(x) if lmi is None else lmi
        if cfg.filter == "mcbf":
            res = lmi_filter(u_nom, lmi, lower=-box, upper=box, solver=cfg.lmi_solver)
            if not res.feasible or res.dual is None:
                return np.zeros(2), False, 0
            dual = np.linalg.eigvalsh(res.dual) if res.solver != "diagonal" else np.diag(res.dual)
            return res.u, True, int(np.sum(dual > 1e-9 * (1.0 + np.abs(dual).max())))
        if cfg.filter == "eigen-step":
            u = eigenstep_filter(u_nom, lmi, lower=-box, upper=box)
            return u, True, int(not np.array_equal(u, u_nom))
        h, grad = self.corridor.value(x), self.corridor.gradient(x)
        if cfg.filter == "scalar-max":
            value, row = max_union(h, grad)
        else:
            value, row = softmax_union(h, grad, cfg.kappa)
        row_res = project(u_nom, row[None], [-cfg.alpha * value], lower=-box, upper=box)
        if not bool(row_res.feasible):
            return np.zeros(2), False, 0
        return np.asarray(row_res.u), True, int(np.sum(row_res.active_mask))

    def step(self) -> StepRecord:
        """Filter the nominal input, apply it for one step and describe the step."""
        x = self.x
        u_nom = self.nominal(x)
        lmi = self.lmi(x)
        u, feasible, n_active = self.filter(x, u_nom, lmi)
        record = self._record(x, u_nom, u, feasible, n_active, lmi)
        self.x = self.system.step(x, u, self.config.dt)
        self.t += self.config.dt
        self.trail.append(self.x.copy())
        self.last = record
        return record

    def final_record(self) -> StepRecord:
        """The current state, with zero inputs (closes a trajectory)."""
        zero = np.zeros(2)
        return self._record(self.x, zero, zero, True, 0, self.lmi(self.x))

    def _record(
        self,
        x: np.ndarray,
        u_nom: np.ndarray,
        u: np.ndarray,
        feasible: bool,
        n_active: int,
        lmi: AffineMatrix,
    ) -> StepRecord:
        """A step record whose barrier value is the union's, :math:`\\lambda_{\\max}(H)`."""
        components = self.corridor.value(x)
        top = np.array([components.max()])
        self.check_finite(u_nom=u_nom, u=u, h=top)
        tol = np.array([self.corridor.violation_tolerance()])
        soft, _ = softmax_union(components, self.corridor.gradient(x), self.config.kappa)
        return StepRecord(
            t=self.t,
            x=x.copy(),
            u_nom=u_nom,
            u=u,
            h=top,
            h_tol=tol,
            status=classify(bool(top[0] < -tol[0]), feasible, u_nom, u),
            goal=self.goal.copy(),
            obstacles=np.zeros((0, 4)),
            n_active=n_active,
            qp_feasible=feasible,
            extras={
                "components": components,
                "largest": int(np.argmax(components)),
                "lmi_min_eig": lmi.min_eigenvalue(u),
                "soft_h": soft,
                "gates": self.corridor.gates.copy(),
                "wall": np.array([self.corridor.wall_x, self.corridor.eps]),
                "plan": -1
                if self.plan is None or self.config.nominal == "straight"
                else self.plan,
                "feasible": feasible,
            },
        )

    def readouts(self) -> dict[str, str]:
        """Live values for the window: lambda_max, the largest component, status, Control
        Modification, the LMI at the applied input and the gate plan (the filter is shown by
        the window's selector)."""
        last = self.last or self.final_record()
        components = self.corridor.value(self.x)
        largest = int(np.argmax(components))
        plan = "direct to goal" if self.plan is None else f"via gate {self.plan + 1}"
        return {
            "λ_max(H)": f"{float(components.max()):+.3f} m²",
            "largest component": "wall (h_0)" if largest == 0 else f"gate {largest} (h_{largest})",
            "status": last.status.label,
            "Control Modification": f"{float(np.linalg.norm(last.u - last.u_nom)):.3f} m/s",
            "λ_min(M(u)) of LMI": f"{last.extras['lmi_min_eig']:+.3f} m²/s",
            "plan": plan,
        }

    # --------------------------------------------------------------------------- metrics

    def sampled_guarantee(self) -> bool:
        r"""Whether the sampled-data safety proposition of the theory page covers this run.

        It holds for the two filters that enforce the top component's CBF row exactly
        (``mcbf`` and ``scalar-max``) when :math:`\alpha\Delta t \le 1` and
        :math:`\Delta t\,u_{\max} \le (1 - \alpha\Delta t)\,w_i/2` for every gate.

        Returns
        -------
        bool
            True if the proposition applies.
        """
        cfg = self.config
        a = cfg.alpha * cfg.dt
        widths = self.corridor.gates[:, 1]
        narrow = bool(widths.size) and cfg.dt * cfg.u_max > (1.0 - a) * float(widths.min()) / 2
        return cfg.filter in ("mcbf", "scalar-max") and a <= 1.0 and not narrow

    def animation(self, traj: Trajectory, **options: Any) -> Any:
        """The run with the wall, its gates and the holding branch (as on the page).

        See :meth:`~cbfdocs.scenarios.base.ObstacleCourse.animation`.
        """
        from ..viz.corridor import animate_corridor

        return animate_corridor(traj, **options)

    def warnings(self) -> list[str]:
        """Settings that are valid but undo part of a guarantee, one sentence each.

        Returns
        -------
        list of str
            The class-K gain against the step, a goal inside the wall band outside every
            gate, no gates at all, and runs the sampled-data proposition does not cover.
        """
        cfg = self.config
        out = super().warnings()
        gates = self.corridor.gates
        if not gates.size:
            out.append(
                "gates='' leaves no gate: the safe set is the two sides of the wall and no "
                "safe path crosses it"
            )
        in_band = abs(cfg.goal[0] - cfg.wall_x) < cfg.eps
        in_gate = bool(gates.size) and bool(
            np.any(np.abs(cfg.goal[1] - gates[:, 0]) < gates[:, 1] / 2)
        )
        if in_band and not in_gate:
            out.append(
                f"the goal {tuple(cfg.goal)} lies in the wall's keep-out band "
                f"(|x - wall_x| < eps = {cfg.eps:g} m) outside every gate: it cannot be "
                "reached safely"
            )
        if not self.sampled_guarantee():
            out.append(
                "the sampled-data safety proposition does not cover this run ("
                + "; ".join(self._uncovered_because())
                + "): safety is measured, not guaranteed"
            )
        return out

    def _uncovered_because(self) -> list[str]:
        """Why :meth:`sampled_guarantee` is False, one phrase per failed hypothesis."""
        cfg = self.config
        a = cfg.alpha * cfg.dt
        reasons = []
        if cfg.filter not in ("mcbf", "scalar-max"):
            reasons.append(f"filter={cfg.filter} does not enforce the top component's row")
        if a > 1.0:
            reasons.append(f"alpha dt = {a:.3g} > 1")
        widths = self.corridor.gates[:, 1]
        if widths.size and a <= 1.0 and cfg.dt * cfg.u_max > (1.0 - a) * float(widths.min()) / 2:
            reasons.append(
                f"the narrowest gate ({float(widths.min()):g} m) is narrower than "
                f"2 dt u_max / (1 - alpha dt) = {2 * cfg.dt * cfg.u_max / (1 - a):.3g} m"
            )
        return reasons

    def metrics(self, traj: Trajectory) -> dict[str, Any]:
        """Demo-1 metrics plus the union's, the gate used and the continuity of the input.

        Parameters
        ----------
        traj : Trajectory
            A run of this scenario.

        Returns
        -------
        dict
            :func:`cbfdocs.sim.common_metrics` (``min_h`` and ``violations`` are those of
            :math:`\\lambda_{\\max}(H)`) plus ``filter``, ``nominal``, ``min_lambda_max``,
            ``gate_used`` (number :math:`i \\ge 1` of the gate of the last crossing of the wall,
            None if it did not cross), ``crossings``, ``planned_gate`` (of the gate plan at the
            start; None for the straight nominal or no crossing),
            ``max_input_jump`` (largest :math:`\\|u_{k+1} - u_k\\|`),
            ``input_total_variation`` (their sum), ``multiplicity_instants`` (times where
            the largest component changes), ``max_jump_near_multiplicity`` and
            ``total_variation_near_multiplicity`` (over the steps within
            :data:`MULTIPLICITY_WINDOW` of one), ``lmi_violations`` (steps whose input
            leaves the MCBF LMI violated beyond rounding) and ``sampled_guarantee``.
        """
        out = common_metrics(traj, self.config.goal_tol)
        jumps = input_jumps(traj)
        instants = multiplicity_instants(traj)
        near = near_instants(traj, instants)
        passes = crossings(traj)
        plan = int(traj.extras["plan"][0])
        eig = traj.extras["lmi_min_eig"][:-1]
        scale = 1e-9 * (1.0 + np.abs(traj.extras["components"][:-1]).max(axis=1))
        out.update(
            filter=self.config.filter,
            nominal=self.config.nominal,
            min_lambda_max=float(traj.h[:, 0].min()),
            gate_used=passes[-1][1] if passes else None,
            crossings=len(passes),
            planned_gate=None if plan < 0 else plan + 1,
            max_input_jump=float(jumps.max()) if jumps.size else 0.0,
            input_total_variation=float(jumps.sum()),
            multiplicity_instants=[float(t) for t in instants],
            max_jump_near_multiplicity=float(jumps[near].max()) if near.any() else 0.0,
            total_variation_near_multiplicity=float(jumps[near].sum()),
            lmi_violations=int(np.sum(eig < -scale)),
            sampled_guarantee=self.sampled_guarantee(),
        )
        return out


def _saturate(u: np.ndarray, limit: float) -> np.ndarray:
    speed = float(np.linalg.norm(u))
    return u * (limit / speed) if speed > limit else u


def _smoothstep(s: float) -> float:
    s = min(1.0, max(0.0, s))
    return s * s * (3.0 - 2.0 * s)


def input_jumps(traj: Trajectory) -> np.ndarray:
    r"""Jumps :math:`\|u_{k+1} - u_k\|` of the applied input between consecutive steps.

    Parameters
    ----------
    traj : Trajectory
        A recorded run (its last row, the final state with zero input, is left out).

    Returns
    -------
    numpy.ndarray, shape (T - 1,)
        One jump per pair of steps; entry ``k`` belongs to the step starting at ``t[k]``.
    """
    u = traj.u[:-1]
    return np.linalg.norm(np.diff(u, axis=0), axis=1)


def multiplicity_instants(traj: Trajectory) -> np.ndarray:
    r"""Times at which the largest component of :math:`H` changes.

    Between two steps where a different component is largest, two components were equal:
    :math:`\lambda_{\max}(H)` had multiplicity two. The instant is placed where the
    difference of the two components, interpolated linearly, crosses zero.

    Parameters
    ----------
    traj : Trajectory
        A run of :class:`OrCorridor` (its ``extras`` hold the components).

    Returns
    -------
    numpy.ndarray
        The instants (s), in order.
    """
    comps = traj.extras["components"]
    largest = np.argmax(comps, axis=1)
    out = []
    for k in np.flatnonzero(largest[1:] != largest[:-1]):
        a, b = largest[k], largest[k + 1]
        before = comps[k, a] - comps[k, b]
        after = comps[k + 1, a] - comps[k + 1, b]
        share = before / (before - after) if before != after else 0.5
        out.append(traj.t[k] + float(np.clip(share, 0.0, 1.0)) * (traj.t[k + 1] - traj.t[k]))
    return np.asarray(out)


def near_instants(
    traj: Trajectory, instants: np.ndarray, window: float = MULTIPLICITY_WINDOW
) -> np.ndarray:
    """Which input jumps lie within ``window`` seconds of a multiplicity instant.

    Parameters
    ----------
    traj : Trajectory
        A recorded run.
    instants : numpy.ndarray
        Times from :func:`multiplicity_instants`.
    window : float, optional
        Half-width of the window (s).

    Returns
    -------
    numpy.ndarray of bool, shape (T - 1,)
        A mask over :func:`input_jumps`; jump ``k`` happens at ``t[k + 1]``.
    """
    times = traj.t[1:-1]
    if not len(instants):
        return np.zeros(times.shape, dtype=bool)
    return np.min(np.abs(times[:, None] - np.asarray(instants)[None]), axis=1) <= window


def crossings(traj: Trajectory) -> list[tuple[float, int | None]]:
    """The crossings of the wall line in a run, with the gate each went through.

    Parameters
    ----------
    traj : Trajectory
        A run of :class:`OrCorridor`.

    Returns
    -------
    list of tuple
        ``(time, gate)`` per crossing: the time (s) of the step that crossed and the number
        :math:`i \\ge 1` of the gate whose band held the robot there (None if none did).
    """
    wall = traj.extras["wall"][:, 0]
    side = np.sign(traj.x[:, 0] - wall)
    out: list[tuple[float, int | None]] = []
    for k in np.flatnonzero(side[1:] * side[:-1] < 0):
        a, b = traj.x[k, 0] - wall[k], traj.x[k + 1, 0] - wall[k]
        y = traj.x[k, 1] + (a / (a - b)) * (traj.x[k + 1, 1] - traj.x[k, 1])
        gates = traj.extras["gates"][k]
        inside = np.flatnonzero(np.abs(y - gates[:, 0]) <= gates[:, 1] / 2 + 1e-9)
        out.append((float(traj.t[k]), int(inside[0]) + 1 if inside.size else None))
    return out

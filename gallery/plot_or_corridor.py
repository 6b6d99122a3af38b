"""
OR-Boolean corridor: pass any one gate, with indefinite matrix CBFs
===================================================================

A robot :math:`\\dot x = u` must cross a wall, and the wall is safe to cross only
through one of its three gates. Safety is an OR: at least :math:`\\varepsilon` from the
wall, *or* level with a gate. Each branch is a smooth component,

.. math::

    h_0 = (x - x_w)^2 - \\varepsilon^2, \\qquad h_i = (w_i/2)^2 - (y - y_i)^2,

and the matrix :math:`H = \\mathrm{diag}(h_0, h_1, h_2, h_3)` turns the OR into one
condition: the safe set is :math:`\\lambda_{\\max}(H) = \\max_i h_i \\ge 0`. The filter
enforces the *indefinite matrix CBF* condition :math:`\\dot H \\succeq
-\\alpha\\lambda_{\\max}(H) I - c_\\perp(\\lambda_{\\max}(H) I - H)`, a linear matrix
inequality in :math:`u`, exactly (:func:`cbfdocs.matrix.lmi_filter`), with the speed box
:math:`|u_j| \\le u_{\\max}` inside the same problem. Theory:
:doc:`/theory/matrix_cbf_or`. Everything runs
:class:`cbfdocs.scenarios.or_corridor.OrCorridor` through :func:`cbfdocs.sim.simulate`,
as ``cbfdocs run or-corridor --json`` does.

.. cbfdocs-explorer:: or-corridor

**Try it.** Press *play*, or drag the time slider. The buttons switch between runs
computed when this page was built: four filters (the exact matrix CBF, one CBF row on
:math:`\\max_i h_i`, a smooth soft-max under-approximation, and the one-step
eigen-gradient correction) on four layouts (the default plan through the nearest gate, a
straight nominal input that runs into the wall level with a solid part, the middle gate
blocked, and a robot that breaks two rows at once). In the first three layouts at most
one row is violated at a time and the eigen-step takes the exact filter's steps; in the
fourth it repairs one row and enters the keep-out band. The gray blocks are the wall's
keep-out band, the gold ones its gates. The robot is green while the filter is inactive,
orange while it modifies the nominal input (gray arrow) into the filtered one (orange
arrow), purple for an infeasible problem and red for a violated constraint. The readouts
are those of the desktop window at the cursor; under them, :math:`\\lambda_{\\max}(H)`
(the OR's value: safe while it is non-negative), the jump of the input between steps
(watch the scalar filter at the instants its largest component changes) and the
modification.
"""

# %%
# How the explorer is made
# ------------------------
# Each combination of the two selectors is one run of 300 steps of 0.05 s: twelve runs,
# two seconds of computing. The wall and its gates come from each run's layout
# (:func:`~cbfdocs.viz.corridor.corridor_regions`).
# :meth:`~cbfdocs.viz.explorer.Explorer.publish` writes the runs, quantised, to the data
# file of this page; run outside the site build it writes ``or-corridor-explorer.html``,
# a page that works offline.

import matplotlib.pyplot as plt
import numpy as np

from cbfdocs.cli import run_command
from cbfdocs.interactive import PlayWindow
from cbfdocs.scenarios import get_demo
from cbfdocs.scenarios.or_corridor import (
    FILTERS,
    OrCorridor,
    OrCorridorConfig,
    input_jumps,
    multiplicity_instants,
)
from cbfdocs.sim import simulate
from cbfdocs.status import SafetyStatus
from cbfdocs.viz.corridor import (
    WORLD,
    CorridorOverlay,
    animate_corridor,
    corridor_regions,
    plot_components,
    plot_input_jumps,
    plot_safe_set_map,
)
from cbfdocs.viz.explorer import Explorer, choice
from cbfdocs.viz.panels import plot_modification, plot_status_band, stacked_panels
from cbfdocs.viz.report import metrics_table
from cbfdocs.viz.scene import SceneRenderer, scene_from_trajectory
from cbfdocs.viz.style import COMPARISON_COLORS, SCENE_STYLE
from cbfdocs.viz.thumbnail import save_thumbnail, telling_row

SLIDE = {"start": (-3.0, 0.9), "goal": (3.0, 0.0), "nominal": "straight"}
BLOCKED = {"gates": ((-1.7, 0.9), (1.7, 0.9))}
# Where the eigen-step and the exact filter part ways ("Where the eigen-step fails"):
# in the other layouts at most one row is violated at a time, and both take the same
# steps.
TWO_ROWS = {
    "start": (-0.9, 0.0),
    "goal": (1.5, 4.3),
    "gates": ((0.0, 0.7),),
    "nominal": "straight",
    "c_perp": 0.05,
}
explorer = Explorer.from_grid(
    "or-corridor",
    [
        choice(
            "filter",
            {
                "matrix CBF": {"filter": "mcbf"},
                "scalar max": {"filter": "scalar-max"},
                "soft-max": {"filter": "softmax"},
                "eigen-step": {"filter": "eigen-step"},
            },
        ),
        choice(
            "layout",
            {
                "gate plan": {},
                "straight into the wall": SLIDE,
                "middle gate blocked": BLOCKED,
                "two rows at once": TWO_ROWS,
            },
        ),
    ],
    steps=300,
    overlay=corridor_regions,
    view=WORLD,
    title="OR corridor: filter and layout",
    caption=(
        "The robot may cross the wall only through a gate; watch which gate each "
        "filter picks and how smoothly."
    ),
)
explorer.publish()

# %%
# The run
# -------
# The explorer's first view as a video. The gold patch is the largest component of
# :math:`H`: the branch of the OR that holds (the robot is safe as long as *one* branch
# holds). It is the wall component while the robot is away from the wall and turns to
# the middle gate's band as the robot enters it.

config = OrCorridorConfig()
robot = OrCorridor(config)
run = simulate(robot, steps=300)
metrics = robot.metrics(run)
anim = animate_corridor(
    run, max_frames=120, title="Indefinite MCBF filter (default layout)"
)
save_thumbnail(anim, "or_corridor", telling_row(run))
# sphinx_gallery_thumbnail_path = "auto_examples/images/cbfdocs_thumb_or_corridor.png"

# %%
# The whole run and its numbers: the smallest :math:`\lambda_{\max}(H)` over the run
# (the union's value; it never goes below zero), the gate used, the time to the goal.


def draw_run(ax, traj, title, legend=False):
    """A run's path over the wall and gates, its scene at the last row."""
    renderer = SceneRenderer(ax, (-5.0, 5.0), (-3.0, 3.0), legend=legend)
    overlay = CorridorOverlay(ax, (-5.0, 5.0), (-3.0, 3.0), legend=legend)
    scene = scene_from_trajectory(traj, len(traj) - 1)
    renderer.update(scene)
    overlay.show_scene(scene)
    ax.set_title(title, fontsize=9)


fig, ax = plt.subplots(figsize=(8.0, 3.9), facecolor="white")
draw_run(
    ax,
    run,
    f"min λ_max(H) = {metrics['min_lambda_max']:.3f} m², gate {metrics['gate_used']}, "
    f"goal at t = {metrics['time_to_goal']:.2f} s",
    legend=True,
)
fig.subplots_adjust(left=0.08, right=0.62)
print(
    metrics_table(
        metrics,
        (
            "min_lambda_max",
            "violations",
            "gate_used",
            "reached_goal",
            "time_to_goal",
        ),
    )
)
print(f"{'multiplicity_instants':26s} {np.round(metrics['multiplicity_instants'], 3)}")


# %%
# Every component over time
# -------------------------
# :math:`\lambda_{\max}(H)` (thick) is the upper envelope of the components. The dashed
# verticals are the *multiplicity instants*: two components are equal there, the largest
# eigenvalue of :math:`H` is double and :math:`\lambda_{\max}` has a kink. Entering the
# gate, :math:`h_2` overtakes :math:`h_0`; leaving it, :math:`h_0` overtakes :math:`h_2`
# again.

fig, axes = stacked_panels([3, 0.8, 1.6], figsize=(7.5, 6.2), hspace=0.55)
plot_components(axes[0], run, log=False)
axes[0].set_ylim(-1.5, 3.0)
plot_status_band(axes[1], run)
plot_modification(axes[2], run)
axes[2].set_title("Control Modification", fontsize=9, loc="left")
fig.subplots_adjust(bottom=0.12, top=0.86)

# %%
# Four filters on the same run
# ----------------------------
# The same layout and nominal input through the four filters: the indefinite MCBF
# (exact), one CBF row on :math:`\max_i h_i` (``scalar-max``), one row on the
# log-sum-exp under-approximation (``softmax``, :math:`\kappa = 30` m⁻²) and the
# eigen-step. The bottom panel is the jump of the input between consecutive steps. At
# the multiplicity instants the scalar filter's row switches from one component's
# gradient to the other's and its input jumps; the matrix filter's rows change
# continuously.

COLORS = dict(zip(FILTERS, COMPARISON_COLORS, strict=False))
runs, reports = {}, {}
for name in FILTERS:
    r_ = OrCorridor(OrCorridorConfig(filter=name))
    runs[name] = simulate(r_, 300)
    reports[name] = r_.metrics(runs[name])

fig, axes = stacked_panels([1.5, 1.5, 2.0], figsize=(7.5, 6.0), hspace=0.3)
plot_input_jumps(axes, runs, COLORS, {"eigen-step": "--"})
axes[0].set_title(
    "dashed verticals: multiplicity instants of the MCBF run", fontsize=9, loc="left"
)
fig.subplots_adjust(top=0.95)

header = (
    f"{'filter':15s} {'violations':>10s} {'min λ_max':>9s} {'max jump':>9s} "
    f"{'jump near':>9s} {'TV near':>8s} {'TV':>6s} {'goal (s)':>8s} {'LMI viol.':>9s}"
)
print(header)
for name, m in reports.items():
    print(
        f"{name:15s} {m['violations']:10d} {m['min_lambda_max']:9.4f} "
        f"{m['max_input_jump']:9.3f} {m['max_jump_near_multiplicity']:9.3f} "
        f"{m['total_variation_near_multiplicity']:8.3f} "
        f"{m['input_total_variation']:6.3f} "
        f"{m['time_to_goal']:8.2f} {m['lmi_violations']:9d}"
    )
for name in FILTERS:  # --full: every step, as the table ran them (past the goal)
    command = run_command("or-corridor", OrCorridorConfig(filter=name), 300, full=True)
    print(f"{name:15s} {command}")

# %%
# "Jump near" and "TV near" count the steps within 0.25 s of a multiplicity instant. In
# this layout the eigen-step takes the same steps as the exact filter (only one row of
# the LMI is ever violated by the nominal input, and then one step is the exact
# projection); it fails elsewhere, below.
#
# Continuity: shrink the time step
# --------------------------------
# Which result says what. The MCBF filter is continuous (the continuity theorem of
# :doc:`/theory/matrix_cbf_or`), so along a path of bounded speed its largest jump
# near the multiplicity instants goes to zero with :math:`\Delta t`, at no stated rate.
# A jump of order :math:`\Delta t` needs a *Lipschitz* filter: this diagonal LMI is a
# QP, and the Lipschitz theorem of :doc:`/theory/point_robot` gives that where the
# active rows and bounds have independent gradients, with a constant that can be large.
# A discontinuous filter keeps a jump of the size of its discontinuity however small
# the step. The table measures all three; the halving of the MCBF jumps is a
# measurement.

dts = (0.05, 0.025, 0.0125, 0.00625)
sweep = {name: [] for name in ("mcbf", "scalar-max", "softmax")}
for dt in dts:
    for name in sweep:
        r_ = OrCorridor(OrCorridorConfig(filter=name, dt=dt))
        sweep[name].append(
            r_.metrics(simulate(r_, round(7.0 / dt)))["max_jump_near_multiplicity"]
        )

fig, ax = plt.subplots(figsize=(6.0, 3.6), facecolor="white")
for name, values in sweep.items():
    ax.loglog(dts, values, "o-", color=COLORS[name], label=name)
ax.loglog(
    dts, np.array(dts) * sweep["mcbf"][0] / dts[0], ":", color="0.5", label="∝ Δt"
)
ax.set_xlabel("time step Δt (s)")
ax.set_ylabel("largest input jump near\nmultiplicity (m/s)")
ax.legend(fontsize=9)
fig.tight_layout()
print(f"{'dt (s)':>8s} " + " ".join(f"{name:>11s}" for name in sweep))
for k, dt in enumerate(dts):
    print(f"{dt:8.5f} " + " ".join(f"{sweep[name][k]:11.4f}" for name in sweep))
print("each row's mcbf entry (the other columns: another --set filter=...):")
for dt in dts:
    dt_config = OrCorridorConfig(filter="mcbf", dt=dt)
    print(
        f"  {run_command('or-corridor', dt_config, round(7.0 / dt), full=True)} --json"
    )

# %%
# The soft-max filter is smooth too, but in this range of steps its jumps shrink more
# slowly than :math:`\Delta t`: with :math:`\kappa = 30` m⁻² its gradient turns from one
# component to the other over a short stretch of the path, a steep but continuous switch
# whose Lipschitz constant grows with :math:`\kappa`, so the rate :math:`O(\Delta t)`
# shows only once the step is shorter than that stretch.
#
# The safe sets as a map
# ----------------------
# The exact OR set is everything outside the red wall band except the gate openings. The
# soft-max barrier :math:`h_\kappa \le \max_i h_i` keeps a smaller set: it loses the
# purple strip along every boundary, where :math:`0 \le \max_i h_i < \log(p)/\kappa`,
# and narrows each gate. A smaller :math:`\kappa` is smoother and loses more; the narrow
# gate of the right-hand map is closed altogether for :math:`\kappa = 10` m⁻².

corridor = config.make_corridor()
fig, axes = plt.subplots(1, 2, figsize=(8.0, 4.4), facecolor="white", sharey=True)
areas = {}
for ax, kappa in zip(axes, (30.0, 10.0), strict=True):
    areas[kappa] = plot_safe_set_map(ax, corridor, kappa, xlim=(-1.2, 1.2))
    ax.set_title(
        f"κ = {kappa:g} m⁻²: loses {areas[kappa]['lost_area']:.2f} m²", fontsize=9
    )
    if ax is axes[0]:
        ax.get_legend().remove()
    else:
        ax.set_ylabel("")
fig.subplots_adjust(left=0.08, right=0.7, wspace=0.08)
for kappa, area in areas.items():
    half = np.sqrt(max(0.0, (0.7 / 2) ** 2 - np.log(len(corridor)) / kappa))
    print(
        f"kappa = {kappa:4g}: lost area {area['lost_area']:.3f} m² of the map; middle "
        "gate "
        f"half-width at the wall centre at most {half:.3f} m (exact: 0.350 m)"
    )

# %%
# A filter does not find the gate for you
# ---------------------------------------
# With the start and the goal both level with no gate, a straight-to-goal nominal drives
# the robot into the wall. Every filter stops it there, safely: :math:`\lambda_{\max}(H)
# \to 0` for the exact filters (and :math:`\log(p)/\kappa` for soft-max, at its smaller
# boundary). None of them "guides the robot toward a gate": a safety filter changes the
# input as little as it can, and standing still at the wall is safe. Finding the gate is
# the nominal input's job: the *gate plan* heads for the mouth of the gate on the
# shortest path (gate 3 here), lines up with it and goes through. It is a continuous
# vector field, not a waypoint switch, so every input jump in the table above belongs to
# the filter alone.

stall = {"start": (-4.0, 0.9), "goal": (4.0, 0.9)}
fig, axes = plt.subplots(1, 2, figsize=(7.8, 3.4), facecolor="white")
print(f"{'filter':15s} {'crossed':>7s} {'final λ_max':>11s}")
for name in FILTERS:
    r_ = OrCorridor(OrCorridorConfig(**stall, nominal="straight", filter=name))
    traj = simulate(r_, 300)
    axes[0].semilogy(
        traj.t, np.maximum(traj.h[:, 0], 1e-8), color=COLORS[name], label=name
    )
    print(f"{name:15s} {r_.metrics(traj)['crossings']:7d} {traj.h[-1, 0]:11.2e}")
axes[0].set_xlabel("time (s)")
axes[0].set_ylabel("λ_max(H) (m²)")
axes[0].set_title("straight nominal: stops at the wall", fontsize=9)
axes[0].legend(fontsize=9)
planned = OrCorridor(OrCorridorConfig(**stall))
planned_run = simulate(planned, 300)
draw_run(
    axes[1],
    planned_run,
    f"gate plan: through gate {planned.metrics(planned_run)['gate_used']}",
)
fig.tight_layout()

# %%
# What :math:`c_\perp` does
# -------------------------
# For the diagonal :math:`H` the condition is one row per component, :math:`\dot h_i \ge
# -\alpha\lambda_{\max} - c_\perp(\lambda_{\max} - h_i)`. The term
# :math:`c_\perp(\lambda_{\max} - h_i)` is zero for the largest component and *loosens*
# the rows of the others: it sets how fast a component that is not holding the OR may
# fall. It adds no cost and penalises nothing. Here the straight nominal meets the wall
# level with no gate and must slide along it to the middle gate. Sliding lowers the
# components of the gates it moves away from, so the sliding speed is bounded by
# :math:`\alpha\lambda_{\max} + c_\perp(\lambda_{\max} - h_i)`: at the wall
# (:math:`\lambda_{\max} \to 0`) the robot with :math:`c_\perp = 0` freezes, a larger
# :math:`c_\perp` lets it slide sooner, and as :math:`c_\perp \to \infty` the rows of
# the other components vanish and the filter approaches the switching scalar one: the
# input changes faster at the multiplicity instants.

slide = SLIDE
fig, axes = plt.subplots(1, 2, figsize=(7.8, 3.4), facecolor="white")
print(f"{'c_perp':>6s} {'reached':>7s} {'goal (s)':>8s} {'jump near':>9s}")
for c_perp, color in zip(
    (0.0, 0.1, 1.0, 10.0), ("#bdbdbd", "#9ecae1", "#3182bd", "#08306b"), strict=True
):
    r_ = OrCorridor(OrCorridorConfig(**slide, c_perp=c_perp))
    traj = simulate(r_, 400)
    m = r_.metrics(traj)
    axes[0].plot(traj.t, traj.x[:, 1], color=color, label=f"c⊥ = {c_perp:g}")
    axes[1].semilogy(traj.t[1:-1], np.maximum(input_jumps(traj), 1e-6), color=color)
    goal_time = "—" if m["time_to_goal"] is None else f"{m['time_to_goal']:.2f}"
    near = m["max_jump_near_multiplicity"]
    print(f"{c_perp:6g} {m['reached_goal']!s:>7s} {goal_time:>8s} {near:9.3f}")
gate = SCENE_STYLE["gate"]
axes[0].axhspan(
    -0.35, 0.35, color=gate.color, alpha=gate.alpha, label="middle gate's band"
)
axes[0].set_xlabel("time (s)")
axes[0].set_ylabel("y (m)")
axes[0].legend(fontsize=9)
axes[1].set_xlabel("time (s)")
axes[1].set_ylabel("input jump (m/s)")
fig.tight_layout()

# %%
# Where the eigen-step fails
# ---------------------------------
# The eigen-step moves the nominal input once along the gradient of the smallest
# eigenvalue of the LMI's matrix :math:`M(u)`, to where its linearisation reaches zero.
# For a diagonal :math:`M` that repairs the *one* most violated row. Here the robot
# approaches the wall just above the only gate, with a small :math:`c_\perp` (0.05) and
# a nominal input pointing up and into the wall. Two rows are violated at once: the wall
# row, the largest component's (the robot approaches the wall too fast), and the gate
# row (it moves away from the gate faster than :math:`c_\perp` allows). The gate row is
# violated more, so the eigen-step repairs it and leaves the wall row broken, and the
# robot enters the keep-out band outside the gate (red dots). The exact filter satisfies
# both rows and stops at the wall, where a straight nominal input leaves it.

case = {
    "start": (-0.9, 0.0),
    "goal": (1.5, 4.3),
    "gates": ((0.0, 0.7),),
    "nominal": "straight",
    "c_perp": 0.05,
}
fig, axes = plt.subplots(1, 2, figsize=(7.8, 3.4), facecolor="white")
print(f"{'filter':15s} {'violations':>10s} {'min λ_max':>9s} {'LMI violations':>14s}")
for name in ("mcbf", "eigen-step"):
    r_ = OrCorridor(OrCorridorConfig(**case, filter=name))
    traj = simulate(r_, 150)
    m = r_.metrics(traj)
    axes[0].plot(traj.x[:, 0], traj.x[:, 1], color=COLORS[name], label=name)
    axes[1].plot(traj.t, traj.h[:, 0], color=COLORS[name], label=name)
    print(
        f"{name:15s} {m['violations']:10d} {m['min_lambda_max']:9.4f} "
        f"{m['lmi_violations']:14d}"
    )
    bad = traj.status == SafetyStatus.VIOLATED
    axes[0].plot(
        traj.x[bad, 0], traj.x[bad, 1], ".", ms=3, color=SafetyStatus.VIOLATED.color
    )
wall = SCENE_STYLE["wall"]
axes[0].axvspan(-0.3, 0.3, color=wall.color, alpha=0.4, label="wall band |x| < ε")
axes[0].axhspan(-0.35, 0.35, color=gate.color, alpha=gate.alpha, label="gate band")
axes[0].set_xlim(-1.0, 1.0)
axes[0].set_ylim(-0.5, 1.5)
axes[0].set_xlabel("x (m)")
axes[0].set_ylabel("y (m)")
axes[0].legend(fontsize=9, loc="upper left")
axes[1].axhline(0.0, color=SafetyStatus.VIOLATED.color, ls=":")
axes[1].set_xlabel("time (s)")
axes[1].set_ylabel("λ_max(H) (m²)")
axes[1].legend(fontsize=9)
fig.tight_layout()

# %%
# Try this
# --------
# Four natural experiments, measured: block the middle gate (the plan
# takes the nearest open one), a larger and a smaller :math:`c_\perp`, a smaller
# :math:`\varepsilon`. Every run stays safe; what changes is the path and the time. (The
# gate numbers of the table count the gates as listed in ``gates``, bottom to top.)

variants = {
    "middle gate blocked": {"gates": ((-1.7, 0.9), (1.7, 0.9))},
    "c⊥ = 8": {"c_perp": 8.0},
    "c⊥ = 0.2": {"c_perp": 0.2},
    "ε = 0.1": {"eps": 0.1},
}
fig, axes = plt.subplots(2, 2, figsize=(7.8, 5.6), facecolor="white")
print(
    f"{'variant':20s} {'gate':>4s} {'goal (s)':>8s} {'min λ_max':>9s} {'max jump':>8s}"
)
variant_commands = []
for ax, (label, change) in zip(axes.ravel(), variants.items(), strict=True):
    variant_config = OrCorridorConfig(**change)
    variant_commands.append(run_command("or-corridor", variant_config, 300, full=True))
    r_ = OrCorridor(variant_config)
    traj = simulate(r_, 300)
    m = r_.metrics(traj)
    y_gate = r_.corridor.gates[m["gate_used"] - 1, 0]
    draw_run(ax, traj, f"{label}: gate at y = {y_gate:g} m, {m['time_to_goal']:.2f} s")
    print(
        f"{label:20s} {m['gate_used']!s:>4s} {m['time_to_goal']:8.2f} "
        f"{m['min_lambda_max']:9.4f} {m['max_input_jump']:8.3f}"
    )
fig.tight_layout()
for label, command in zip(variants, variant_commands, strict=True):
    print(f"{label:20s} {command}")

# %%
# The two exact paths agree
# -------------------------
# The corridor's LMI is diagonal, so the filter solves it as four linear rows with the
# exact QP. The SDP path (Clarabel's semidefinite cone) solves the same problem as a
# matrix inequality; over a whole run the two inputs agree to the SDP's accuracy.

sdp = OrCorridor(OrCorridorConfig(lmi_solver="sdp"))
sdp_run = simulate(sdp, 300)
print(
    f"largest |u_sdp - u_rows| over the run: {np.abs(sdp_run.u - run.u).max():.1e} m/s"
)
print(f"multiplicity instants: {np.round(multiplicity_instants(sdp_run), 3)} s")

# %%
# The desktop lab
# ---------------
# The same scenario runs live in a window on your computer. After ``pip install`` (or
# ``make venv`` in a checkout), open it with::
#
#     cbfdocs play or-corridor
#
# * **click** on either side of the wall: move the goal there (the plan picks a gate);
# * **drag** a gate along the wall: the safe set changes under the running robot;
# * **selector**: the filter, as in the explorer above;
# * **sliders**: :math:`\varepsilon`, :math:`c_\perp`, :math:`\alpha` and
#   :math:`u_{\max}` change the running filter at once;
# * **Reset** restarts from the start, **Pause** stops and resumes the clock.
#
# The picture below is that window, drawn by the same class
# (:class:`cbfdocs.interactive.PlayWindow`) while this page was built, four seconds
# into the default run, entering the middle gate.

spec = get_demo("or-corridor")
window = PlayWindow(spec, spec.make(spec.config_cls()))
window.advance(80)
fig = window.freeze()

# sphinx_gallery_start_ignore
# The prose above states these; the page fails to build if they stop being true.
assert metrics["violations"] == 0 and metrics["min_lambda_max"] >= 0
assert reports["mcbf"]["violations"] == 0 and reports["mcbf"]["lmi_violations"] == 0
assert np.abs(sdp_run.u - run.u).max() < 1e-5
assert sweep["mcbf"][-1] < sweep["mcbf"][0] / 4  # continuous: shrinks with dt
assert len(explorer.runs) == 16
# sphinx_gallery_end_ignore

plt.show()

# %%
# Rerun from the shell, for example the eigen-step case::
#
#     cbfdocs run or-corridor --set filter=eigen-step --set nominal=straight \
#         --set start=-0.9,0 --set goal=1.5,4.3 --set gates=0,0.7 --set c_perp=0.05 \
#         --steps 150 --json
#
# .. details:: Differences from CBF Lab
#
#    * **Smooth components.** CBF Lab writes each branch as
#      :math:`h_i = \max(|x - x_w| - \varepsilon, D_i)`, with a maximum and an absolute
#      value: neither is differentiable, and a matrix CBF needs the derivative of every
#      entry. Here the wall component is :math:`(x - x_w)^2 - \varepsilon^2` and each
#      gate's is :math:`(w_i/2)^2 - (y - y_i)^2`; :math:`\lambda_{\max}` of their
#      diagonal matrix is exactly the OR (:doc:`/theory/matrix_cbf_or`).
#    * **The filter.** CBF Lab corrects the nominal input by one step along the gradient
#      of the smallest eigenvalue. That repairs one violated row and can leave another
#      broken (the eigen-step case above enters the keep-out band); here the matrix
#      inequality is solved exactly, and the eigen-step is kept as
#      ``filter=eigen-step`` only for that comparison.
#    * **The speed limit.** It is a box inside the same problem, not a cap afterwards.

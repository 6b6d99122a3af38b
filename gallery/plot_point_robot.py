"""
2-D point robot: obstacle avoidance and deadlock resolution
===========================================================

A single integrator :math:`\\dot x = u` drives to a goal past four obstacles. Its
nominal input :math:`u_{nom} = k(x_g - x)` knows nothing about them; the CBF-QP safety
filter changes it as little as possible so that every barrier :math:`h_i(x) = \\|x -
c_i\\|^2 - r_i^2` keeps :math:`\\dot h_i + \\alpha h_i \\ge 0`, with the speed limit
:math:`\\|u\\|_\\infty \\le u_{\\max}` inside the same QP.

.. cbfdocs-explorer:: point-robot

**Try it.** Press *play*, or drag the time slider. The sliders switch between runs
computed when this page was built: :math:`\\alpha` (how late the robot may brake) and
the margin :math:`r_{safe}` (the dashed safe-set boundary). Click the scene to send the
robot to the nearest of the nine goals (white circles). The robot is green while the
filter is inactive, orange while it modifies the nominal input (gray arrow) into the
filtered one (orange arrow), purple for an infeasible QP and red for a violated
constraint. The readouts are those of the desktop window at the cursor; under them, the
status strip and the metrics over time.

The theory is on :doc:`/theory/point_robot`; everything here runs
:class:`cbfdocs.scenarios.point_robot.PointRobot` through :func:`cbfdocs.sim.simulate`,
the same loop as ``cbfdocs run point-robot --json``.
"""

# %%
# How the explorer is made
# ------------------------
# Each combination of the three controls is one run of the scenario, at most 35 s long:
# three values of :math:`\alpha`, three margins and nine goals make 81 runs, about ten
# seconds of computing.
# :meth:`~cbfdocs.viz.explorer.Explorer.publish` writes them, quantised, to the data
# file of this page; run outside the site build it writes ``point-robot-explorer.html``,
# a page that works offline.

import matplotlib.pyplot as plt
import numpy as np

from cbfdocs.cli import run_config
from cbfdocs.interactive import PlayWindow
from cbfdocs.scenarios import get_demo
from cbfdocs.scenarios.point_robot import PointRobot, PointRobotConfig
from cbfdocs.sim import simulate
from cbfdocs.viz import animate, plot_metrics
from cbfdocs.viz.explorer import Explorer, goal_picker, numeric
from cbfdocs.viz.scene import SceneRenderer, scene_from_trajectory
from cbfdocs.viz.style import COMPARISON_COLORS, SCENE_STYLE
from cbfdocs.viz.thumbnail import save_thumbnail, telling_row

GOALS = [
    (4.5, 0.2),
    (4.5, 1.8),
    (4.5, -1.8),
    (2.6, 1.6),
    (2.6, -1.6),
    (1.5, 0.1),
    (-0.7, 2.0),
    (-0.7, -2.0),
    (-4.0, 1.8),
]
explorer = Explorer.from_grid(
    "point-robot",
    [
        numeric("alpha", [0.5, 2.0, 8.0], label="α (1/s)", default=2.0),
        numeric("r_safe", [0.0, 0.25, 0.5], label="r_safe (m)", default=0.25),
        goal_picker(GOALS),
    ],
    steps=700,  # 35 s: every run that can reach its goal does so well before
    title="Point robot: α, margin and goal",
    caption=(
        "The gray arrow is where the robot wants to go, the orange one what the "
        "filter lets it do; watch it skirt the dashed margins."
    ),
)
explorer.publish()

# %%
# The default run
# ---------------
# The same run as the explorer's first view, as a video: the clock in the corner, the
# status strip under the scene.

config = PointRobotConfig()
robot = PointRobot(config)
run = simulate(robot, steps=400)
metrics = robot.metrics(run)
anim = animate(run, title="CBF-QP point robot, default layout")
save_thumbnail(anim, "point_robot", telling_row(run))
# sphinx_gallery_thumbnail_path = "auto_examples/images/cbfdocs_thumb_point_robot.png"

# %%
# The whole run at a glance, and the numbers behind the claims on this page: the
# smallest barrier value over the run is non-negative, so the robot never crossed a
# safe-set boundary.

fig, ax = plt.subplots(figsize=(7.5, 3.6), facecolor="white")
renderer = SceneRenderer(ax, (-5.2, 5.2), (-2.2, 2.2))
renderer.update(scene_from_trajectory(run, len(run) - 1))
ax.set_title(
    f"min h(x) = {metrics['min_h']:.3f} m², violations = {metrics['violations']}, "
    f"time to goal = {metrics['time_to_goal']:.2f} s",
    fontsize=10,
)
fig.subplots_adjust(left=0.08, right=0.6)
print(f"smallest barrier value   {metrics['min_h']:.3f} m²")
print(f"violations               {metrics['violations']}")
print(f"infeasible steps         {metrics['infeasible_steps']}")
print(f"time to goal             {metrics['time_to_goal']:.2f} s")
print(f"largest ‖u − u_nom‖      {metrics['max_modification']:.3f} m/s")
print(f"mean ‖u − u_nom‖         {metrics['mean_modification']:.3f} m/s")
print(f"deadlock resolutions     {metrics['deadlocks_resolved']}")


# %%
# The four metrics over time
# --------------------------
# Minimum barrier value, safety status, control modification
# :math:`\|u - u_{nom}\|` and deadlock resolutions.

fig = plot_metrics(run, title="Default layout: the four metrics")

# %%
# Deadlock: the goal straight behind an obstacle
# ----------------------------------------------
# With :math:`u_{nom} = k(x_g - x)` and the goal directly behind one obstacle, the
# filtered input vanishes on the boundary at :math:`c + r\,(c - x_g)/\|c - x_g\|`: the
# filter exactly cancels the nominal input there. That point is a saddle, unstable along
# the boundary, so the detector (low progress with high modification over a 1 s window)
# adds one tangential push to the nominal input and sends the sum through the same
# filter: the push cannot break a constraint.

deadlock_layout = {
    "start": (-3.0, 0.0),
    "goal": (3.0, 0.0),
    "obstacles": ((0.0, 0.0, 1.0),),
}
stuck_report = run_config(
    "point-robot", PointRobotConfig(**deadlock_layout, deadlock=False), steps=500
)
free_report = run_config(
    "point-robot", PointRobotConfig(**deadlock_layout, deadlock=True), steps=500
)
stuck_robot, stuck = stuck_report["_scenario"], stuck_report["_trajectory"]
free_robot, free = free_report["_scenario"], free_report["_trajectory"]
c, g = np.array([0.0, 0.0]), np.array([3.0, 0.0])
r = 1.0 + PointRobotConfig().r_safe
predicted = c + r * (c - g) / np.linalg.norm(c - g)
print(f"predicted deadlock point      ({predicted[0]:.3f}, {predicted[1]:.3f}) m")
print(f"without resolution, stops at  ({stuck.x[-1, 0]:.3f}, {stuck.x[-1, 1]:.3f}) m")
for name, robot_, traj in (("off", stuck_robot, stuck), ("on", free_robot, free)):
    m = robot_.metrics(traj)
    arrival = (
        "never" if m["time_to_goal"] is None else f"after {m['time_to_goal']:.2f} s"
    )
    print(
        f"resolution {name:3s}: goal reached {arrival}, "
        f"{m['deadlocks_resolved']} push(es), min h = {m['min_h']:.3f} m²"
    )
for report in (stuck_report, free_report):
    print(f"  {report['command']}")

fig, axes = plt.subplots(
    1, 2, figsize=(7.5, 3.2), facecolor="white", gridspec_kw={"width_ratios": [1.2, 1]}
)
for traj, label, color in (
    (stuck, "resolution off", COMPARISON_COLORS[1]),
    (free, "resolution on", COMPARISON_COLORS[0]),
):
    axes[0].plot(traj.x[:, 0], traj.x[:, 1], color=color, label=label)
    axes[1].plot(
        traj.t, np.linalg.norm(traj.x - traj.goal, axis=1), color=color, label=label
    )
obstacle, margin = SCENE_STYLE["obstacle"], SCENE_STYLE["margin"]
axes[0].add_patch(plt.Circle((0, 0), 1.0, color=obstacle.color, alpha=obstacle.alpha))
axes[0].add_patch(plt.Circle((0, 0), r, fill=False, linestyle="--", color=margin.color))
axes[0].plot(*predicted, "kx", markersize=9, label="predicted deadlock")
axes[0].plot(*g, "k*", markersize=12, label="goal")
axes[0].set_aspect("equal")
axes[0].set_xlabel("x (m)")
axes[0].set_ylabel("y (m)")
axes[0].legend(fontsize=9, loc="lower left")
for k in np.flatnonzero(free.deadlock_event):
    axes[1].axvline(free.t[k], color=COMPARISON_COLORS[2], linestyle="--", label="push")
axes[1].set_xlabel("time (s)")
axes[1].set_ylabel("distance to goal (m)")
axes[1].legend(fontsize=9)
fig.tight_layout()

# %%
# Conservatism against performance: sweeping alpha and r_safe
# -----------------------------------------------------------
# A larger :math:`\alpha` lets the robot approach the boundary faster (it brakes later);
# a larger margin :math:`r_{safe}` keeps it further from the obstacles. Each row is one
# run of the default layout; *clearance* is the smallest distance from the robot to an
# obstacle's surface over the run (not to the safe boundary). :math:`\alpha \le 1/\Delta
# t = 20` keeps the discrete-time guarantee of the theory page. At :math:`r_{safe} =
# 0.6` the margins close the gaps between the obstacles: the robot waits, safe, at the
# tip of a wedge, and the deadlock push cannot open a passage that does not exist
# (``--``: goal not reached; a planner, not a safety filter, has to find the way
# around).


def sweep(key, values):
    """Run the default layout once per value of one parameter, as the CLI does."""
    rows = []
    for value in values:
        m = run_config("point-robot", PointRobotConfig(**{key: value}), steps=800)
        clearance = m["min_surface_distance"]
        rows.append(
            (value, clearance, m["time_to_goal"], m["path_length"], m["violations"])
        )
        commands.append(m["command"])
    return rows


commands = []


alphas = sweep("alpha", [0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0])
margins = sweep("r_safe", [0.0, 0.1, 0.2, 0.3, 0.45, 0.6])
print(
    f"{'param':>7s} {'value':>6s} {'clearance':>9s} {'time':>7s} "
    f"{'path':>7s} {'viol':>4s}"
)
for key, rows in (("alpha", alphas), ("r_safe", margins)):
    for value, clearance, time, path, viol in rows:
        shown = "--" if time is None else f"{time:.2f} s"
        print(
            f"{key:>7s} {value:6g} {clearance:7.3f} m {shown:>7s} "
            f"{path:5.2f} m {viol:4d}"
        )
print("each row, from the shell (add --json for every metric):")
for command in commands:
    print(f"  {command}")

fig, axes = plt.subplots(1, 2, figsize=(7.5, 3.3), facecolor="white")
for (key, rows, marker), color in zip(
    (("α", alphas, "o"), ("r_safe", margins, "s")), COMPARISON_COLORS, strict=False
):
    rows = [row for row in rows if row[2] is not None]
    clearance = [row[1] for row in rows]
    style = {"marker": marker, "color": color, "label": f"sweep {key}"}
    axes[0].plot(clearance, [row[2] for row in rows], **style)
    axes[1].plot(clearance, [row[3] for row in rows], **style)
    for row in rows:
        axes[0].annotate(
            f"{row[0]:g}",
            (row[1], row[2]),
            fontsize=9,
            textcoords="offset points",
            xytext=(3, 3),
        )
axes[0].set_ylabel("time to goal (s)")
axes[1].set_ylabel("path length (m)")
for ax in axes:
    ax.set_xlabel("smallest clearance (m)")
    ax.legend(fontsize=9)
fig.tight_layout()

# %%
# Several active constraints at once
# ----------------------------------
# Between two obstacles whose safe discs almost touch, both constraints are active
# together: the QP solution lies on the intersection of two half-spaces, which no
# single-constraint formula produces. The lower panel counts the active rows of the QP
# at each step.

gap_robot = PointRobot(
    PointRobotConfig(
        start=(-3.0, 0.2),
        goal=(3.0, -0.2),
        obstacles=((0.0, 0.8, 0.55), (0.0, -0.8, 0.55)),
        r_safe=0.1,
    )
)
gap = simulate(gap_robot, steps=300)
fig, axes = plt.subplots(
    2, 1, figsize=(7.5, 5.0), facecolor="white", gridspec_kw={"height_ratios": [2, 1]}
)
renderer = SceneRenderer(axes[0], (-3.4, 3.4), (-1.6, 1.6), legend=False)
renderer.update(scene_from_trajectory(gap, int(np.argmax(gap.n_active))))
axes[1].step(gap.t, gap.n_active, where="post", color=COMPARISON_COLORS[0])
axes[1].set_xlabel("time (s)")
axes[1].set_ylabel("active rows")
axes[1].set_yticks([0, 1, 2])
fig.tight_layout()
print(
    f"steps with two active constraints: {int(np.sum(gap.n_active == 2))}, "
    f"min h = {gap_robot.metrics(gap)['min_h']:.3f} m²"
)

# %%
# Where obstacle-by-obstacle projection fails
# -------------------------------------------
# A cheaper filter applies the single-obstacle closed form to one obstacle after the
# other (:func:`cbfdocs.qp.sequential_projection`). Each projection can undo the
# previous one. Two overlapping obstacles form a wedge in front of the goal: the exact
# QP stops the robot at the wedge's tip (its constraints admit no forward motion, and
# the robot stays safe), while the sequential projection lets it slide into, and
# through, one of the two obstacles (the table gives the smallest barrier value of
# each). A red robot marks the violation.

wedge = {
    "start": (-3.0, 0.0),
    "goal": (3.0, 0.1),
    "obstacles": ((0.0, 0.5, 0.5), (0.0, -0.5, 0.5)),
    "r_safe": 0.1,
    "alpha": 5.0,
}
fig, axes = plt.subplots(1, 2, figsize=(7.5, 2.9), facecolor="white", sharey=True)
print(
    f"{'filter':>10s} {'min h_1':>8s} {'min h_2':>8s} {'violations':>10s} "
    f"{'reached goal':>12s}"
)
wedge_commands = []
for ax, method in zip(axes, ("exact", "sequential"), strict=True):
    m = run_config("point-robot", PointRobotConfig(**wedge, filter=method), steps=300)
    traj = m["_trajectory"]
    wedge_commands.append(m["command"])
    h1, h2 = np.nanmin(traj.h, axis=0).round(3) + 0.0  # + 0.0: no '-0.000'
    reached = "yes" if m["reached_goal"] else "no"
    print(f"{method:>10s} {h1:8.3f} {h2:8.3f} {m['violations']:10d} {reached:>12s}")
    renderer = SceneRenderer(ax, (-3.3, 3.3), (-1.4, 1.4), legend=False)
    worst = int(np.argmin(traj.min_h))
    renderer.update(scene_from_trajectory(traj, worst))
    ax.set_title(f"{method}: min h = {m['min_h']:.3f} m²", fontsize=10)
fig.tight_layout()
for command in wedge_commands:
    print(command)

# %%
# The desktop lab
# ---------------
# The same scenario runs live in a window on your computer, where you edit the layout
# while the robot moves. After ``pip install`` (or ``make venv`` in a checkout), open it
# with::
#
#     cbfdocs play point-robot
#
# * **click** on empty space: move the goal there;
# * **drag** an obstacle (press inside its safe disc): move it, even onto the robot's
#   path;
# * **sliders**: :math:`\alpha`, :math:`r_{safe}`, :math:`u_{\max}` and the slack weight
#   :math:`\rho` (leftmost: off, the hard QP) change the running filter at once;
# * **Reset** restarts from the start, **Add obstacle** puts one in the middle,
#   **Pause** stops and resumes the clock;
# * the readouts on the right are the four metrics, as in the explorer above.
#
# The picture below is that window, drawn by the same class
# (:class:`cbfdocs.interactive.PlayWindow`) while this page was built, three seconds
# into the default run.

spec = get_demo("point-robot")
window = PlayWindow(spec, spec.make(spec.config_cls()))
window.advance(60)
fig = window.freeze()

# sphinx_gallery_start_ignore
# The prose above states these; the page fails to build if they stop being true.
assert metrics["violations"] == 0 and metrics["min_h"] >= 0
assert (
    free_robot.metrics(free)["reached_goal"]
    and not stuck_robot.metrics(stuck)["reached_goal"]
)
assert int(np.sum(gap.n_active == 2)) > 0
assert len(explorer.runs) == 81
# sphinx_gallery_end_ignore

plt.show()

# %%
# Every table above prints the ``cbfdocs run`` command of each of its rows: paste one
# into a shell, add ``--json``, and the same numbers come back.
#
# .. details:: Differences from CBF Lab
#
#    * **Obstacle colour.** CBF Lab draws the obstacles red, the colour of a violated
#      constraint; here they are gray, so that a red robot shows against them.
#    * **The filter.** CBF Lab approximates the QP by projecting on one obstacle's
#      half-space after another. That is not the QP's solution when two constraints are
#      active, and it can break safety (the wedge above); here the QP is solved exactly
#      (:func:`cbfdocs.qp.project`) and the sequential projection is kept only for that
#      comparison.
#    * **Slack.** CBF Lab always relaxes the constraints with a slack of weight
#      :math:`\rho \gg 1`; here the QP is hard by default (infeasibility is a status
#      with an emergency stop) and the slack is an option (``--set rho=...``), because a
#      slack trades the guarantee for feasibility.

"""
2-D double integrator: high-order CBFs with acceleration and speed limits
=========================================================================

The robot now controls its acceleration: :math:`\\dot p = v`, :math:`\\dot v = u`. A
circle barrier :math:`h_0 = \\|p - o\\|^2 - r^2` does not see :math:`u` in its first
derivative (:math:`\\dot h_0 = 2(p - o)^\\top v`), so the filter enforces the high-order
condition :math:`\\dot h_1 + \\alpha_2 h_1 \\ge 0` on :math:`h_1 = \\dot h_0 + \\alpha_1
h_0`, which is linear in :math:`u`. The speed limit :math:`\\|v\\| \\le v_{\\max}` is a
first-order CBF and the acceleration box :math:`\\|u\\|_\\infty \\le u_{\\max}` sits
inside the same exact QP.

.. cbfdocs-explorer:: double-integrator

**Try it.** Press *play* or drag the time slider. The controls switch between runs
computed when this page was built: the gains :math:`\\alpha_1 = \\alpha_2` (larger: the
robot brakes later and harder), the acceleration limit :math:`u_{\\max}` and where that
limit is applied (``qp``: inside the QP, ``clip``: by clipping the QP's answer
afterwards). The limits are small enough to bind: large gains with a small limit ask for
more braking than the box allows, the QP becomes infeasible (purple), the fallback
brakes as hard as it can, and the robot may still enter the margin (red); clipping the
QP's answer instead shows other runs. Only at :math:`\\alpha = 2` with :math:`u_{\\max}
= 0.75` m/s² does the QP never ask for more than the limit, and the two ways give the
same run (the page's default run, below, has :math:`u_{\\max} = 2`). The cyan arrow is
the velocity; gray and orange are the nominal and filtered accelerations.

Theory: :doc:`/theory/hocbf`. Everything runs
:class:`cbfdocs.scenarios.double_integrator.DoubleIntegratorHOCBF` through
:func:`cbfdocs.sim.simulate`, as ``cbfdocs run double-integrator --json`` does.
"""

# %%
# How the explorer is made
# ------------------------
# Two gains, three acceleration limits and the two ways of applying the limit: 12 runs
# of the default layout, at most 50 s each, computed when the page is built.

import matplotlib.pyplot as plt
import numpy as np

from cbfdocs.cli import run_config
from cbfdocs.interactive import PlayWindow
from cbfdocs.scenarios import get_demo
from cbfdocs.scenarios.double_integrator import (
    DoubleIntegratorConfig,
    DoubleIntegratorHOCBF,
    active_hocbf_barrier,
)
from cbfdocs.sim import simulate
from cbfdocs.status import SafetyStatus
from cbfdocs.viz import animate
from cbfdocs.viz.explorer import Explorer, config_choice, numeric
from cbfdocs.viz.panels import plot_status_band, stacked_panels
from cbfdocs.viz.scene import SceneRenderer, scene_from_trajectory
from cbfdocs.viz.style import COMPARISON_COLORS
from cbfdocs.viz.thumbnail import save_thumbnail, telling_row

explorer = Explorer.from_grid(
    "double-integrator",
    [
        numeric(
            ("alpha1", "alpha2"), [2.0, 4.0], label="gains α1 = α2 (1/s)", default=2.0
        ),
        numeric("u_max", [0.25, 0.5, 0.75], label="u_max (m/s²)", default=0.5),
        config_choice(
            DoubleIntegratorConfig,
            "limits",
            label="acceleration limit",
            labels={"qp": "inside the QP", "clip": "clipped after"},
        ),
    ],
    steps=1000,  # 50 s; the CLI's default 3,000 covers its slowest slider setting
    title="Double integrator: gains and acceleration limit",
    caption=(
        "The robot steers its acceleration; watch when it starts braking and whether "
        "the limit lets it stop in time."
    ),
)
explorer.publish()

# %%
# The default run
# ---------------
# The robot brakes and turns *before* the boundary because :math:`h_1` also penalises
# the approach speed.

config = DoubleIntegratorConfig()
robot = DoubleIntegratorHOCBF(config)
run = simulate(robot, steps=750)
metrics = robot.metrics(run)
anim = animate(run, title="HOCBF double integrator, default layout")
save_thumbnail(anim, "hocbf", telling_row(run))
# sphinx_gallery_thumbnail_path = "auto_examples/images/cbfdocs_thumb_hocbf.png"

# %%
# The whole run, and its numbers: the smallest :math:`h_0` and :math:`h_1` over the run,
# the largest speed and acceleration against their limits.

fig, ax = plt.subplots(figsize=(7.5, 3.6), facecolor="white")
renderer = SceneRenderer(ax, (-5.2, 5.2), (-2.2, 2.2), velocity=True)
renderer.update(scene_from_trajectory(run, len(run) - 1))
ax.set_title(
    f"min h0 = {metrics['min_h0']:.3f} m², min h1 = {metrics['min_h1']:.3f} m²/s,\n"
    f"max speed = {metrics['max_speed']:.2f} m/s (v_max = {config.v_max:g} m/s)",
    fontsize=10,
)
fig.subplots_adjust(left=0.08, right=0.6)
print(f"smallest h0 (position)   {metrics['min_h0']:.3f} m²")
print(f"smallest h1 (velocity)   {metrics['min_h1']:.3f} m²/s")
print(f"violations               {metrics['violations']}")
print(f"infeasible steps         {metrics['infeasible_steps']}")
print(
    f"largest speed            {metrics['max_speed']:.2f} m/s (limit {config.v_max:g})"
)
print(
    f"largest |u| component    {metrics['max_accel']:.2f} m/s² (limit {config.u_max:g})"
)
print(f"time to goal             {metrics['time_to_goal']:.2f} s")

# %%
# Barriers, speed, acceleration and status over time
# --------------------------------------------------
# One curve per obstacle for :math:`h_0` (position) and :math:`h_1` (velocity-aware),
# the speed against :math:`v_{\max}`, each acceleration component against :math:`\pm
# u_{\max}`, and the status band. The barrier axes are cut at 4 m² and 4 m²/s: what
# matters is how close to zero they come.


def plot_hocbf_panels(traj, cfg, title):
    """h0 and h1 per obstacle, speed, acceleration components and status over time."""
    fig, axes = stacked_panels([2, 2, 0.8, 1.5, 1.5], figsize=(7.5, 9.0), hspace=0.45)
    for i in range(traj.h.shape[1]):
        color = COMPARISON_COLORS[i]
        axes[0].plot(traj.t, traj.h[:, i], color=color, label=f"obstacle {i}")
        axes[1].plot(
            traj.t, traj.extras["h1"][:, i], color=color, label=f"obstacle {i}"
        )
    for ax, name in ((axes[0], "h$_0$ (m$^2$)"), (axes[1], "h$_1$ (m$^2$/s)")):
        ax.axhline(0.0, color=SafetyStatus.VIOLATED.color, linestyle=":")
        ax.set_ylabel(name)
        ax.set_ylim(-0.3, 4.0)
        ax.legend(fontsize=9, ncol=3, loc="upper right")
    plot_status_band(axes[2], traj)
    axes[3].plot(traj.t, traj.extras["speed"], color=COMPARISON_COLORS[0], label="‖v‖")
    axes[3].axhline(cfg.v_max, color="k", linestyle="--", label="v$_{max}$")
    axes[3].set_ylabel("speed (m/s)")
    axes[3].legend(fontsize=9, loc="lower right")
    axes[4].plot(traj.t[:-1], traj.u[:-1, 0], color=COMPARISON_COLORS[0], label="u$_x$")
    axes[4].plot(traj.t[:-1], traj.u[:-1, 1], color=COMPARISON_COLORS[1], label="u$_y$")
    for bound in (cfg.u_max, -cfg.u_max):
        axes[4].axhline(bound, color="k", linestyle="--")
    axes[4].set_ylabel("accel. (m/s$^2$)")
    axes[4].legend(fontsize=9, ncol=2, loc="lower right")
    fig.suptitle(title)
    fig.subplots_adjust(bottom=0.1)
    return fig


fig = plot_hocbf_panels(run, config, "Default layout")

# %%
# The gains alpha1 and alpha2: earlier braking, gentler transients
# ----------------------------------------------------------------
# A head-on approach to one obstacle at 1.2 m/s with the nominal input pushing on.
# Smaller gains switch the filter on further away and keep the robot further from the
# boundary; the distance at switch-on is where the status first turns orange (the gains
# (0.75, 0.75) and (1, 3) are active from the very start, 3.3 m away). Every start here
# has :math:`h_1(x_0) \ge 0`, which the guarantee needs (:doc:`/theory/hocbf`).

approach = {
    "start": (-4.0, 0.0),
    "v0": (1.2, 0.0),
    "goal": (3.0, 0.0),
    "obstacles": ((0.0, 0.0, 0.5),),
    "u_max": 4.0,
    "v_max": 3.0,
    "kp": 0.3,
    "kv": 0.0,
    "dt": 0.01,
}
fig, ax = plt.subplots(figsize=(7.5, 3.4), facecolor="white")
print(f"{'alpha1':>6s} {'alpha2':>6s} {'switch-on distance':>18s} {'min h0':>9s}")
h1_starts = []
for (a1, a2), color in zip(
    ((0.75, 0.75), (1.0, 3.0), (2.0, 2.0), (4.0, 4.0)), COMPARISON_COLORS, strict=False
):
    gains = DoubleIntegratorConfig(**approach, alpha1=a1, alpha2=a2)
    m = run_config("double-integrator", gains, steps=600)
    r_, traj = m["_scenario"], m["_trajectory"]
    on = int(np.argmax(traj.status == SafetyStatus.MODIFIED))
    gap = float(np.linalg.norm(traj.x[on, :2])) - 0.5 - r_.config.r_safe
    ax.plot(traj.t, traj.x[:, 0], color=color, label=f"α1 = {a1:g}, α2 = {a2:g}")
    h1_starts.append(float(r_.constraints(traj.x[0])[3][0]))
    print(f"{a1:6g} {a2:6g} {gap:16.2f} m {m['min_h0']:6.3f} m²")
    print(f"    {m['command']}")
ax.axhline(-0.5 - config.r_safe, color="k", linestyle="--", label="safe boundary")
ax.set_xlabel("time (s)")
ax.set_ylabel("x position (m)")
ax.legend(fontsize=9, loc="lower right")
fig.tight_layout()
# sphinx_gallery_start_ignore
assert min(h1_starts) >= 0, (
    "the comparison is only fair from starts the guarantee covers"
)
# sphinx_gallery_end_ignore

# %%
# The feasibility edge: a generous and a too-small acceleration limit
# -------------------------------------------------------------------
# The HOCBF row needs some deceleration; if the box cannot provide it the QP has no
# solution. That is a status, not a crash: the robot turns purple and the defined
# fallback is maximum braking (:func:`cbfdocs.scenarios.double_integrator.max_braking`).
# Braking late and weakly may still not save it: an infeasible QP means the guarantee is
# gone. The video shows the too-small limit: orange while the filter still copes, purple
# once no input satisfies the HOCBF row and the box, red when the robot enters the
# margin.

edge = {
    "start": (-1.6, 0.05),
    "v0": (1.5, 0.0),
    "goal": (3.0, 0.0),
    "obstacles": ((0.0, 0.0, 0.5),),
    "alpha1": 3.0,
    "alpha2": 3.0,
    "kp": 1.0,
}
fig, axes = plt.subplots(1, 2, figsize=(7.5, 3.0), facecolor="white", sharey=True)
print(f"{'u_max':>10s} {'infeasible steps':>16s} {'violations':>10s} {'min h0':>9s}")
edge_runs = {}
for ax, u_max in zip(axes, (4.0, 0.6), strict=True):
    edge_config = DoubleIntegratorConfig(**edge, u_max=u_max)
    m = run_config("double-integrator", edge_config, steps=150)
    traj = m["_trajectory"]
    edge_runs[u_max] = (traj, m)
    print(
        f"{u_max:5g} m/s² {m['infeasible_steps']:16d} {m['violations']:10d} "
        f"{m['min_h0']:6.3f} m²\n    {m['command']}"
    )
    renderer = SceneRenderer(ax, (-1.9, 1.2), (-1.0, 1.0), legend=False, velocity=True)
    worst = int(np.argmax(traj.status)) if np.any(traj.status > 1) else len(traj) - 1
    renderer.update(scene_from_trajectory(traj, worst))
    ax.set_title(
        f"u_max = {u_max:g} m/s²: {m['infeasible_steps']} infeasible", fontsize=10
    )
fig.tight_layout()
edge_anim = animate(
    edge_runs[0.6][0],
    max_frames=90,
    fps=15,
    title="u_max = 0.6 m/s²: infeasible (purple), then violated (red)",
)

# %%
# Box inside the QP against clipping afterwards
# ---------------------------------------------
# A tempting shortcut solves the QP without limits and clips the acceleration
# afterwards. A clipped solution can leave the constraint's half-space: in this approach
# the boxed QP stays feasible and safe for the whole run, while clip-after enters the
# obstacle's margin.

clip_case = {
    "start": (-2.5, -0.5),
    "v0": (1.2, -0.4),
    "goal": (-0.6, 0.5),
    "obstacles": ((0.0, 0.0, 0.6),),
    "u_max": 0.8,
    "alpha1": 3.0,
    "alpha2": 3.0,
    "v_max": 1.6,
    "kp": 2.0,
}
fig, axes = plt.subplots(1, 2, figsize=(7.5, 3.2), facecolor="white", sharey=True)
print(f"{'limits':>6s} {'violations':>10s} {'infeasible':>10s} {'min h0':>9s}")
clip_metrics = {}
for ax, mode in zip(axes, ("qp", "clip"), strict=True):
    clip_config = DoubleIntegratorConfig(**clip_case, limits=mode)
    m = clip_metrics[mode] = run_config("double-integrator", clip_config, steps=250)
    traj = m["_trajectory"]
    print(
        f"{mode:>6s} {m['violations']:10d} {m['infeasible_steps']:10d} "
        f"{m['min_h0']:6.3f} m²\n    {m['command']}"
    )
    renderer = SceneRenderer(ax, (-2.7, 1.2), (-1.4, 1.4), legend=False, velocity=True)
    renderer.update(scene_from_trajectory(traj, int(np.argmin(traj.min_h))))
    ax.set_title(f"limits = {mode}: min h0 = {m['min_h0']:.3f} m²", fontsize=10)
fig.tight_layout()

# %%
# Slack on and off
# ----------------
# The relaxed QP pays a slack :math:`\delta = \sum_i \lambda_i / \rho` whenever a row is
# active, so for small :math:`\rho` (here 100 and 10) it lets :math:`h_0` dip below
# zero, by an amount that shrinks as :math:`\rho` grows; the hard QP never does. At
# :math:`\rho = 1000` these 6 s end before the dip crosses the boundary, but a robot
# that keeps pressing settles at :math:`h_0^\star = -\lambda/(\rho\,\alpha_1\alpha_2)
# < 0` for every finite :math:`\rho` (:doc:`/theory/hocbf`, "The slack lets the robot
# rest inside the margin"); the longer run printed below crosses it. Same head-on
# approach, nominal input pushing into the obstacle.

fig, ax = plt.subplots(figsize=(7.5, 3.2), facecolor="white")
print(f"{'rho':>6s} {'min h0':>10s} {'violations':>10s}")
for rho, color in zip((None, 1000.0, 100.0, 10.0), COMPARISON_COLORS, strict=False):
    slack = DoubleIntegratorConfig(**{**approach, "kp": 3.0}, rho=rho)
    m = run_config("double-integrator", slack, steps=600)
    traj = m["_trajectory"]
    label = "hard (no slack)" if rho is None else f"ρ = {rho:g}"
    ax.plot(traj.t, traj.h[:, 0], color=color, label=label)
    shown = "off" if rho is None else f"{rho:g}"
    print(f"{shown:>6s} {m['min_h0']:7.3f} m² {m['violations']:10d}")
    print(f"    {m['command']}")
long_press = run_config(
    "double-integrator",
    DoubleIntegratorConfig(**{**approach, "kp": 3.0}, rho=1000.0),
    steps=3000,
)
print(
    f"rho = 1000 over 30 s: min h0 = {long_press['min_h0']:.2e} m², "
    f"{long_press['violations']} violated rows\n    {long_press['command']}"
)
ax.axhline(0.0, color=SafetyStatus.VIOLATED.color, linestyle=":")
ax.set_ylim(-0.25, 1.0)
ax.set_xlabel("time (s)")
ax.set_ylabel("h$_0$ (m$^2$), cut at 1")
ax.legend(fontsize=9, loc="upper right")
fig.tight_layout()

# %%
# A head-on case in closed form
# -----------------------------
# On the x axis with a box that never binds, the HOCBF row holds with *equality* once
# the filter switches on, so :math:`h_0` solves :math:`\ddot h_0 + (\alpha_1 +
# \alpha_2)\dot h_0 + \alpha_1\alpha_2 h_0 = 0`: :math:`h_1(s) = h_1^{on} e^{-\alpha_2
# s}` and :math:`h_0(s) = h_0^{on} e^{-\alpha_1 s} + h_1^{on}(e^{-\alpha_2 s} -
# e^{-\alpha_1 s}) /(\alpha_1 - \alpha_2)`
# (:func:`~cbfdocs.scenarios.double_integrator.active_hocbf_barrier`). The braking
# profile follows from :math:`s_c = \|p - o\| = \sqrt{h_0 + r^2}`: :math:`u = -\ddot
# s_c`. The robot approaches the boundary without reaching it.

a1, a2 = 1.5, 2.5
head_on = DoubleIntegratorConfig(
    start=(-3.0, 0.0),
    v0=(1.2, 0.0),
    goal=(3.0, 0.0),
    obstacles=((0.0, 0.0, 0.5),),
    r_safe=0.0,
    u_max=50.0,
    v_max=10.0,
    kp=1e-4,
    kv=0.0,
    dt=0.002,
    alpha1=a1,
    alpha2=a2,
)
r_ = DoubleIntegratorHOCBF(head_on)
traj = simulate(r_, steps=3000)
on = int(np.argmax(traj.status == SafetyStatus.MODIFIED))
s = traj.t[on:] - traj.t[on]
h0_closed = active_hocbf_barrier(s, traj.h[on, 0], traj.extras["h1"][on, 0], a1, a2)
distance_closed = np.sqrt(h0_closed + 0.5**2) - 0.5
distance_run = np.linalg.norm(traj.x[on:, :2], axis=1) - 0.5
speed_closed = -np.gradient(distance_closed, s)
accel_closed = np.gradient(
    speed_closed, s
)  # the braking profile u_x = -d²(distance)/dt²
print(
    f"filter switches on at t = {traj.t[on]:.3f} s, "
    f"{distance_run[0]:.3f} m from the boundary"
)
print(
    f"max |distance(run) - distance(closed form)| = "
    f"{np.max(np.abs(distance_run - distance_closed)):.2e} m"
)
print(
    f"max |u_x(run) - u_x(closed form)| = "
    f"{np.max(np.abs(traj.u[on:-2, 0] - accel_closed[:-2])):.2e} m/s²"
)
print(f"distance left after {s[-1]:.1f} s: {distance_run[-1]:.4f} m (never reaches 0)")

fig, axes = plt.subplots(2, 1, figsize=(7.5, 5.0), sharex=True, facecolor="white")
axes[0].plot(traj.t[on:], distance_run, label="simulation (dt = 2 ms)")
axes[0].plot(traj.t[on:], distance_closed, "--", label="closed form")
axes[0].set_ylabel("distance to boundary (m)")
axes[0].legend(fontsize=9)
axes[1].plot(traj.t[on:-1], traj.u[on:-1, 0], label="simulation u$_x$")
axes[1].plot(traj.t[on:], accel_closed, "--", label="closed form")
axes[1].set_ylabel("acceleration (m/s$^2$)")
axes[1].set_xlabel("time (s)")
axes[1].legend(fontsize=9)
fig.tight_layout()

# %%
# The desktop lab
# ---------------
# The same scenario runs live in a window on your computer::
#
#     cbfdocs play double-integrator
#
# * **click** on empty space: move the goal there; **drag** an obstacle to move it;
# * **sliders**: the gains :math:`\alpha_1, \alpha_2`, the limits :math:`u_{\max}` and
#   :math:`v_{\max}`, and the slack weight :math:`\rho` (leftmost: off) change the
#   running filter at once;
# * **Reset**, **Add obstacle** and **Pause** as their names say;
# * the readouts: the smallest :math:`h_0` and :math:`h_1`, the speed, the largest
#   acceleration component and the status.
#
# Below, that window drawn by :class:`cbfdocs.interactive.PlayWindow` while this page
# was built, two seconds into the default run.

spec = get_demo("double-integrator")
window = PlayWindow(spec, spec.make(spec.config_cls()))
window.advance(100)
fig = window.freeze()

# sphinx_gallery_start_ignore
# The prose above states these; the page fails to build if they stop being true.
assert metrics["violations"] == 0 and metrics["infeasible_steps"] == 0
assert long_press["min_h0"] < 0 and long_press["violations"] > 0
assert (
    edge_runs[4.0][1]["infeasible_steps"] == 0 and edge_runs[4.0][1]["violations"] == 0
)
assert edge_runs[0.6][1]["infeasible_steps"] > 0 and edge_runs[0.6][1]["violations"] > 0
assert (
    clip_metrics["qp"]["violations"] == 0
    and clip_metrics["qp"]["infeasible_steps"] == 0
)
assert clip_metrics["clip"]["violations"] > 0
assert len(explorer.runs) == 12
# sphinx_gallery_end_ignore

plt.show()

# %%
# Rerun from the shell, for example the clip-after case::
#
#     cbfdocs run double-integrator --set start=-2.5,-0.5 --set v0=1.2,-0.4 \
#         --set goal=-0.6,0.5 --set obstacles=0,0,0.6 --set u_max=0.8 \
#         --set alpha1=3 --set alpha2=3 --set v_max=1.6 --set kp=2 \
#         --set limits=clip --steps 250 --json
#
# .. details:: Differences from CBF Lab
#
#    * **Obstacle colour.** CBF Lab draws the obstacles red, the colour of a violated
#      constraint; here they are gray, so that a red robot shows against them.
#    * **Acceleration limits.** CBF Lab solves the HOCBF half-space without limits and
#      clips the acceleration afterwards. A clipped answer can leave the half-space, and
#      the robot then enters the margin (the clip-after case above); here the box is a
#      constraint of the same exact QP, and an infeasible QP is a status with a defined
#      fallback (maximum braking), not a silent violation. Clipping is kept as
#      ``limits=clip`` to show the difference.
#    * **Speed limit.** CBF Lab lists a speed limit among its controls without saying
#      how it is kept; here it is a first-order CBF row of the same QP.

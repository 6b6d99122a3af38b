"""
2-D robot with a RISE disturbance observer and vector-valued CBFs
=================================================================

A single integrator :math:`\\dot x = u + d(x, t)` drives to a goal past four obstacles
while an unknown disturbance, bounded by :math:`\\|d\\| \\le \\bar d`, pushes it around.
A RISE observer estimates :math:`d`; the safety filter keeps every barrier :math:`B_i(x)
= r_i^2 - \\|x - o_i\\|^2 \\le 0` with one robust row per obstacle, :math:`\\nabla
B_i^\\top u \\le -\\gamma_i(x) - \\chi_i(x)`, where the margin :math:`\\chi_i =
\\min\\{\\bar d\\|\\nabla B_i\\|, \\nabla B_i^\\top \\hat d + \\tilde
d_{UB}(t)\\|\\nabla B_i\\|\\}` shrinks as the estimate improves.

.. cbfdocs-explorer:: rise-observer

**Try it.** Press *play* or drag the time slider. The buttons switch between runs
computed when this page was built: the safety filter (one that ignores the disturbance,
the worst-case robust one and the observer-aided one) and the disturbance (a constant
wind, with a vortex or a sinusoidal gust added). The light-blue arrows are the true
disturbance field :math:`d(x, t)`, the pink arrow at the robot is the RISE estimate
:math:`\\hat d`; under the readouts, the status strip, the smallest barrier value, the
two norms :math:`\\|d\\|` and :math:`\\|\\hat d\\|`, the estimation error against the
bound the filter uses, and the number of active constraints.

The theory is on :doc:`/theory/rise_observer`; everything here runs
:class:`cbfdocs.scenarios.rise_observer.RiseObserverScenario`, the same object as
``cbfdocs run rise-observer --json`` and ``cbfdocs play rise-observer``.
"""

# %%
# How the explorer is made
# ------------------------
# Every filter the scenario offers (read from its configuration) under three
# disturbances: nine runs, with the field drawn on a 1 m grid
# (:func:`cbfdocs.viz.fields.explorer_overlay`).

from dataclasses import replace

import matplotlib.pyplot as plt
import numpy as np

from cbfdocs.cli import run_command, run_config
from cbfdocs.interactive import PlayWindow
from cbfdocs.observers import FILTER_KINDS, GAMMA_FORMS, error_bound
from cbfdocs.scenarios import get_demo
from cbfdocs.scenarios.rise_observer import (
    RiseObserverConfig,
    RiseObserverScenario,
    simulate_with_switches,
    switch_settings,
)
from cbfdocs.sim import simulate
from cbfdocs.viz import view_limits
from cbfdocs.viz.explorer import Explorer, choice, config_choice
from cbfdocs.viz.fields import (
    BOUND_COLOR,
    DisturbanceOverlay,
    animate_disturbed,
    explorer_overlay,
    field_at_row,
    plot_error_bound,
    plot_observer_metrics,
)
from cbfdocs.viz.panels import plot_min_h
from cbfdocs.viz.scene import SceneRenderer, scene_from_trajectory
from cbfdocs.viz.style import COMPARISON_COLORS, SCENE_STYLE
from cbfdocs.viz.thumbnail import save_thumbnail, telling_row

explorer = Explorer.from_grid(
    "rise-observer",
    [
        config_choice(
            RiseObserverConfig,
            "filter",
            label="safety filter",
            labels={
                "unaware": "ignores d",
                "worst-case": "worst case",
                "observer": "observer-aided",
            },
        ),
        choice(
            "disturbance",
            {
                "wind": {},
                "wind + vortex": {"vortex": True},
                "wind + gust": {"gust": True},
            },
        ),
    ],
    overlay=explorer_overlay(spacing=1.0),
    title="RISE observer: safety filter and disturbance",
    caption=(
        "An unknown wind pushes the robot; watch the estimate (pink arrow) catch up "
        "and the filter keep the robot out of the margins."
    ),
)
explorer.publish()

# %%
# The run
# -------
# Here the disturbances change while the robot drives, as a user of the desktop window
# would switch them: the wind blows from the start, the vortex is switched on at 5 s and
# the gust at 10 s. At each switch the estimate catches up within about a second.

STEPS = 400
SWITCHES = {5.0: ("vortex",), 10.0: ("gust",)}  # time (s) -> disturbances toggled

config = RiseObserverConfig()
robot = RiseObserverScenario(config)
run = simulate_with_switches(robot, STEPS, SWITCHES)
metrics = robot.metrics(run)
anim = animate_disturbed(
    run, robot.disturbance, title="RISE observer + vector CBF (observer-aided filter)"
)
save_thumbnail(anim, "rise_observer", telling_row(run))
# sphinx_gallery_thumbnail_path = "auto_examples/images/cbfdocs_thumb_rise_observer.png"

# %%
# The run at its closest approach to an obstacle once the vortex is on, with the path so
# far. The smallest barrier value :math:`\min_i h_i = -\max_i B_i` stays positive over
# the whole run: the robot never entered a safety margin, although the disturbance is
# unknown to it.

fig, ax = plt.subplots(figsize=(8.0, 4.0), facecolor="white")
xlim, ylim = (-5.2, 5.2), (-2.6, 2.0)
renderer = SceneRenderer(ax, xlim, ylim)
overlay = DisturbanceOverlay(ax, xlim, ylim, arrow_scale=renderer.arrow_scale)
after_vortex = int(np.searchsorted(run.t, 5.0))
closest = after_vortex + int(np.argmin(run.min_h[after_vortex:]))
renderer.update(scene_from_trajectory(run, closest))
field = field_at_row(run, robot.disturbance, closest, overlay.points)
overlay.update(run.x[closest], field, run.extras["d_hat"][closest])
ax.set_title(
    f"min h = {metrics['min_h']:.3f} m², violations = {metrics['violations']}, "
    f"time to goal = {metrics['time_to_goal']:.2f} s",
    fontsize=10,
)
fig.subplots_adjust(left=0.08, right=0.6)
print(f"smallest barrier value         {metrics['min_h']:.3f} m²")
print(f"violations                     {metrics['violations']}")
print(f"infeasible steps               {metrics['infeasible_steps']}")
print(f"time to goal                   {metrics['time_to_goal']:.2f} s")
print(f"mean ‖u − u_nom‖               {metrics['mean_modification']:.3f} m/s")
print(f"final estimation error         {metrics['final_estimation_error']:.3f} m/s")
print(f"rows above the stated bound    {metrics['bound_violations']}")
print(f"rows above the filter's bound  {metrics['filter_bound_violations']}")
print(f"from the shell: {run_command('rise-observer', robot.config, STEPS, full=True)}")

# %%
# The five metrics, and the bound
# -------------------------------
# From the top: :math:`\|\hat d\|` against :math:`\|d\|` (the two norms), the
# components, the estimation error :math:`\|\tilde d\| = \|d - \hat d\|` against the
# stated bound :math:`\tilde d_{UB}(t) = 2\bar d e^{-\lambda t}` (restarted at each
# switch), the safety status, and the active constraints (the CBF is active where the
# count is positive).
#
# The bound holds through every transient, but not for long after: the error settles at
# a floor of a few centimetres per second, while :math:`2\bar d e^{-\lambda t}` decays
# to zero. The floor is the chattering of the sampled sign term
# :math:`\beta\,\mathrm{dir}(\tilde x)`: with observer substeps :math:`\Delta t_o =
# \Delta t / n_{\mathrm{sub}}` the error circles at :math:`\beta\sqrt{\Delta t_o/(\alpha
# + k_d)}` (:func:`cbfdocs.observers.sampling_residual`, see
# :doc:`/theory/rise_observer`). The red dots count those rows (``bound_violations``).
# The filter therefore adds a sampling allowance to the bound, so that the bound stays
# consistent with the sampling: :math:`\epsilon = \beta(2\sqrt{\Delta t_o/(\alpha +
# k_d)} + \Delta t)`, twice that residual plus what a disturbance with :math:`\|\dot d\|
# \le \beta` (the working rule for :math:`\beta`, below) can change during one control
# step. That is the dashed line, which the error never crosses in this run
# (``filter_bound_violations``).

fig = plot_observer_metrics(run, title="Observer-aided filter: estimate, error, status")
print(
    f"decay rate lambda = {metrics['decay_rate']:.2f} 1/s; "
    "rows above the stated bound: "
    f"{metrics['bound_violations']} of {len(run)} (first at "
    f"{metrics['first_bound_violation']:.2f} s); above the filter's bound: "
    f"{metrics['filter_bound_violations']}; sampling allowance "
    f"{metrics['sampling_allowance']:.3f} m/s"
)

# %%
# Three filters, the same run
# ---------------------------
# The first filter ignores the disturbance (:math:`\chi_i = 0`); the worst-case robust
# CBF assumes it always pushes towards the obstacle at full strength (:math:`\chi_i =
# \bar d\|\nabla B_i\|`); the observer-aided CBF uses the estimate and its error bound
# (the table's rows, in the scenario's order). The filter that ignores the disturbance
# lets the wind push the robot into a margin; the worst-case filter is safe but keeps a
# wide berth and arrives late; the observer-aided filter is safe and nearly as direct as
# the unaware one. Where the estimate says that the disturbance pushes *away* from an
# obstacle, its margin is negative and it modifies the input even less than the unaware
# filter.

filters = FILTER_KINDS  # ignore the disturbance, worst case, observer-aided
colors = dict(zip(filters, COMPARISON_COLORS, strict=False))
unaware, worst_case, aided = filters
runs = {}
print(
    f"{'filter':>11s} {'min h':>9s} {'violations':>10s} {'time to goal':>12s} "
    f"{'mean ‖u − u_nom‖':>16s}"
)
for name in filters:
    filter_config = RiseObserverConfig(filter=name)
    scheduled = replace(filter_config, **switch_settings(filter_config, SWITCHES))
    m = run_config("rise-observer", scheduled, steps=STEPS)
    traj = m["_trajectory"]
    runs[name] = (traj, m)
    arrival = "--" if m["time_to_goal"] is None else f"{m['time_to_goal']:.2f} s"
    print(
        f"{name:>11s} {m['min_h']:6.3f} m² {m['violations']:10d} {arrival:>12s} "
        f"{m['mean_modification']:12.3f} m/s"
    )
    print(f"    {m['command']}")

fig, axes = plt.subplots(
    2,
    1,
    figsize=(7.5, 6.4),
    facecolor="white",
    layout="constrained",
    gridspec_kw={"height_ratios": [1.4, 1]},
)
low = min(float(traj.x[:, 1].min()) for traj, _ in runs.values()) - 0.3
renderer = SceneRenderer(axes[0], xlim, (low, ylim[1]), legend=False)
renderer.update(scene_from_trajectory(runs[aided][0], 0))
for name in filters:
    traj, m = runs[name]
    axes[0].plot(traj.x[:, 0], traj.x[:, 1], color=colors[name], lw=1.6, label=name)
    worst = int(np.argmin(traj.min_h))
    axes[0].plot(*traj.x[worst], "o", color=colors[name], ms=5)
    plot_min_h(
        axes[1], traj, label=f"{name}: min h = {m['min_h']:.3f} m²", color=colors[name]
    )
axes[0].legend(
    fontsize=9,
    loc="upper left",
    title="filter (dot: closest approach)",
    title_fontsize=9,
)
axes[0].set_title("The same disturbances under three safety filters", fontsize=10)
axes[1].set_xlabel("time (s)")
axes[1].set_ylim(-0.5, 3.0)
axes[1].legend(fontsize=9)


# %%
# Why gamma_i must be class-K
# ---------------------------
# A tempting choice is :math:`\gamma_i(x) = \gamma\max\{B_i(x), 0\}`. On the safe set
# :math:`B_i \le 0`, so that term is zero and the constraint becomes :math:`\nabla
# B_i^\top (u + d) \le 0`: no obstacle may ever be approached, at any distance. With a
# positive margin it is worse: :math:`\nabla B_i^\top u \le -\chi_i < 0` makes the robot
# *retreat* from every obstacle, however far, at the speed of the margin. The class-K
# form :math:`\gamma_i(x) = \gamma B_i(x)` (i.e. :math:`\dot h_i \ge -\gamma h_i` for
# :math:`h_i = -B_i`) allows an approach that slows down near the boundary. With the max
# form the robot backs away from the obstacles and never reaches the goal.

class_k_form, max_form = GAMMA_FORMS  # gamma B_i, and gamma max{B_i, 0}
max_robot = RiseObserverScenario(RiseObserverConfig(gamma_form=max_form))
max_run = simulate(max_robot, STEPS)
max_metrics = max_robot.metrics(max_run)
reached = "reached" if max_metrics["reached_goal"] else "did not reach"
print(
    f"gamma max{{B_i, 0}}: the robot {reached} the goal; it ends "
    f"{np.linalg.norm(max_run.x[-1] - max_run.goal[-1]):.2f} m from it, "
    f"with min h = {max_metrics['min_h']:.2f} m² (it never got close)"
)
fig, ax = plt.subplots(figsize=(7.5, 3.6), facecolor="white")
renderer = SceneRenderer(ax, *view_limits(max_run), legend=False)
renderer.update(scene_from_trajectory(max_run, len(max_run) - 1))
classk = runs[aided][0]
ax.plot(
    classk.x[:, 0],
    classk.x[:, 1],
    color=COMPARISON_COLORS[0],
    lw=1.4,
    ls="--",
    label=r"class-K $\gamma_i = \gamma B_i$",
)
ax.plot(
    [],
    [],
    color=SCENE_STYLE["trail"].color,
    label=r"$\gamma_i = \gamma \max\{B_i, 0\}$ (its trail)",
)
ax.legend(fontsize=9, loc="upper left")
ax.set_title(
    r"$\gamma_i = \gamma\max\{B_i, 0\}$ drives the robot away from every obstacle",
    fontsize=10,
)
fig.tight_layout()

# %%
# Gain studies
# ------------
# Gains that are too small slow the observer's convergence; gains that are too large
# cause oscillations. Each run below has the wind and the gust on, 1 mm of position
# noise in the observer's measurement and the observer-aided filter, and changes one
# gain. For each, :math:`\lambda`, the time from which :math:`\|\tilde d\| \le 0.1\bar
# d` (settling), the largest error over the last quarter of the run, how often the error
# exceeds the stated bound (rows, and the first time), and how often it exceeds the
# bound the filter uses (the stated bound plus the allowance, ``> used``) are
# *measured*.

studies = {
    "default (3, 2, 1)": {},
    "α = 1.1 (small)": {"alpha": 1.1},
    "α = 30 (large)": {"alpha": 30.0},
    "k_d = 0.2 (small)": {"k_d": 0.2},
    "k_d = 30 (large)": {"k_d": 30.0},
    "β = 0.05 (small)": {"beta": 0.05},
    "β = 5 (large)": {"beta": 5.0},
}


def seconds(value, missing):
    """A time (s) for the table, or ``missing`` if there is none."""
    return missing if value is None else f"{value:.2f} s"


study_runs = {}
print(
    f"{'gains':>18s} {'λ':>5s} {'settling':>9s} {'late err':>9s} {'> bound':>8s} "
    f"{'first':>7s} {'> used':>6s} {'viol':>4s}"
)
study_commands = []
for label, gains in studies.items():
    study_config = RiseObserverConfig(gust=True, noise=1e-3, **gains)
    m = run_config("rise-observer", study_config, steps=STEPS, full=True)
    traj = m["_trajectory"]
    study_runs[label] = (traj, m)
    study_commands.append(f"{label:>18s}: {m['command']}")
    print(
        f"{label:>18s} {m['decay_rate']:5.2f} "
        f"{seconds(m['settling_time'], 'never'):>9s} "
        f"{m['late_estimation_error']:9.3f} {m['bound_violations']:8d} "
        f"{seconds(m['first_bound_violation'], '--'):>7s} "
        f"{m['filter_bound_violations']:6d} "
        f"{m['violations']:4d}"
    )
print("\n".join(study_commands))

# %%
# What the table shows:
#
# * small :math:`\alpha` or :math:`k_d`: :math:`\lambda` is small, the stated bound
#   decays slowly and holds, but the filter then stays close to the worst case for a
#   long time;
# * large :math:`\alpha` or :math:`k_d`: raising one gain alone does not raise
#   :math:`\lambda = \tfrac12\min\{\alpha - 1, k_d\}`, which the other gain caps, so
#   both runs keep the default's :math:`\lambda`. What differs is the noise:
#   :math:`k_d\tilde x` feeds the measurement noise straight into :math:`\hat d`, so the
#   :math:`k_d = 30` run has the largest late error of the three, settles last, and its
#   error even exceeds the filter's bound; the :math:`\alpha = 30` run settles first of
#   the three, with a late error no larger than the default's (the numbers are printed
#   below);
# * small :math:`\beta`: the sign term cannot follow the gust (:math:`\beta` is far
#   below the gust's rate bound :math:`2\pi a/T`, printed below), and the error never
#   settles;
# * large :math:`\beta`: the sampled sign term chatters, an oscillation of
#   :math:`\hat d` of size :math:`\beta\sqrt{\Delta t_o/(\alpha + k_d)}`.
#
# The filter's allowance grows with :math:`\beta` too, so the chattering is covered; the
# estimate lagging behind a disturbance that changes faster than :math:`\beta` is not.

default, big_alpha, big_kd = (
    study_runs[key][1]
    for key in ("default (3, 2, 1)", "α = 30 (large)", "k_d = 30 (large)")
)
for name, m in {"default": default, "α = 30": big_alpha, "k_d = 30": big_kd}.items():
    print(
        f"{name:>8s}: λ = {m['decay_rate']:.2f} 1/s, "
        f"settling {m['settling_time']:.2f} s, "
        f"late error {m['late_estimation_error']:.3f} m/s, "
        f"{m['filter_bound_violations']} rows above the filter's bound"
    )
small_beta = study_runs["β = 0.05 (small)"][1]
print(
    f"gust rate bound 2πa/T = {small_beta['rate_bound']:.2f} m/s², "
    "against β = 0.05 m/s²"
)
# sphinx_gallery_start_ignore
# the bullets above describe these numbers
assert default["decay_rate"] == big_alpha["decay_rate"] == big_kd["decay_rate"]
assert big_alpha["settling_time"] < default["settling_time"] < big_kd["settling_time"]
assert big_alpha["late_estimation_error"] <= default["late_estimation_error"]
assert big_kd["late_estimation_error"] > default["late_estimation_error"]
assert big_kd["filter_bound_violations"] > 0 and small_beta["settling_time"] is None
# sphinx_gallery_end_ignore

fig, axes = plt.subplots(
    4, 2, figsize=(7.5, 8.5), sharex=True, sharey=True, facecolor="white"
)
for ax, (label, (traj, m)) in zip(axes.flat[:-1], study_runs.items(), strict=True):
    plot_error_bound(ax, traj)
    ax.set_title(f"{label}: λ = {m['decay_rate']:.2f} 1/s", fontsize=9)
    ax.get_legend().remove()
    ax.set_ylabel("")
handles, labels = axes.flat[0].get_legend_handles_labels()
axes.flat[-1].axis("off")
axes.flat[-1].legend(handles[:3], labels[:3], loc="center", fontsize=10)
for ax in axes[:, 0]:
    ax.set_ylabel("error (m/s)")
for ax in axes[-1]:
    ax.set_xlabel("time (s)")
fig.tight_layout()

# %%
# The gain condition is a safety condition
# ----------------------------------------
# The observer-aided filter trusts :math:`\hat d` up to the bound. If :math:`\beta` is
# below the disturbance's rate of change, the estimate lags, the bound is wrong, and the
# filter lets the robot into the margin. A gust at 1.5 s period straight into an
# obstacle that the robot presses against (its rate bound :math:`2\pi a/T` is the column
# ``rate bound``):

press = {"start": (-3.0, 0.0), "goal": (3.0, 0.0), "obstacles": ((0.0, 0.0, 1.0),)}
fast_gust = {"wind_angle": 0.0, "wind_speed": 0.3, "gust": True, "gust_angle": 0.0}
fast_gust.update(gust_amplitude=0.4, gust_period=1.5)
print(
    f"{'beta':>5s} {'rate bound':>10s} {'beta >= rate':>12s} {'min h (m²)':>11s} "
    f"{'violations':>10s}"
)
for beta in (0.5, 1.0, 2.5):
    beta_config = RiseObserverConfig(**press, **fast_gust, beta=beta)
    m = run_config("rise-observer", beta_config, steps=300)
    print(
        f"{beta:5.1f} {m['rate_bound']:10.2f} "
        f"{'yes' if m['beta_dominates_rate'] else 'no':>12s} "
        f"{m['min_h']:11.3f} {m['violations']:10d}"
    )
    print(f"    {m['command']}")

# %%
# This page's rule for :math:`\beta` is :math:`\beta \ge \sup\|\dot d\|` (the column
# ``beta >= rate``). It is a working rule, not the theorem's hypothesis, which also
# involves a bound on :math:`\|\ddot d\|`; the page measures whether the bound holds
# rather than proving it (see :doc:`/theory/rise_observer`). Nor is the rule necessary:
# the run at the top of the page (wind from the start, the vortex switched on at 5 s,
# the gust at 10 s) ends with :math:`\beta = 1` below its rate bound, printed below (the
# vortex's part assumes that the robot crosses the vortex core at top speed), and there
# the estimate keeps up: no violation, no row above the filter's bound. The safety test
# over 100 random layouts (``tests/test_rise_observer.py``) stays within the rule: it
# picks :math:`\beta` above the rate bound of each drawn disturbance.

speed = config.speed_bound()
on_at_end = robot.disturbance.enabled  # the components on at the end of the run
parts = {
    name: robot.disturbance.components[name].rate_bound(speed) for name in on_at_end
}
print(
    f"rate bound at the end of the run: {metrics['rate_bound']:.2f} m/s² = "
    + " + ".join(f"{rate:.2f} ({name})" for name, rate in parts.items())
    + f"; beta = {config.beta} m/s²; violations {metrics['violations']}, "
    "rows above the "
    f"filter's bound {metrics['filter_bound_violations']}"
)
# sphinx_gallery_start_ignore
# the text above says: beta below the rate bound, yet safe and within the filter's bound
assert not metrics["beta_dominates_rate"]
assert metrics["violations"] == metrics["filter_bound_violations"] == 0
# sphinx_gallery_end_ignore

# %%
# When the assumed bound is too small
# -----------------------------------
# Every robust filter on this page trusts a number: :math:`\bar d`, the largest norm the
# disturbance may have. The worst-case margin :math:`\chi_i = \bar d\|\nabla B_i\|`
# and the observer's error bound :math:`2\bar d e^{-\lambda t}` are both built on it.
# If the true disturbance is stronger, nothing is guaranteed any more. Here a steady
# wind of 0.8 m/s pushes the robot straight into an obstacle it presses against, and
# the worst-case filter is told :math:`\bar d = 0.8` m/s (the truth) or
# :math:`\bar d = 0.2` m/s (an underestimate).

under = {**press, "wind_angle": 0.0, "wind_speed": 0.8, "d_max": None}
under["filter"] = "worst-case"
print(f"{'d_bar':>6s} {'true |d|':>9s} {'min h (m²)':>11s} {'violations':>10s}")
underestimate = {}
for d_bar in (0.8, 0.2):
    m = run_config("rise-observer", RiseObserverConfig(**under, d_bar=d_bar), 400)
    underestimate[d_bar] = m
    print(f"{d_bar:6.1f} {0.8:9.1f} {m['min_h']:11.3f} {m['violations']:10d}")
    print(f"    {m['command']}")

# %%
# With the right bound the robot holds its ground at the margin; with a quarter of it
# the filter leaves too little room and the wind pushes the robot across the boundary.
# A bound is a hypothesis of the guarantee, and the guarantee is only as good as the
# bound: estimate it from data with a safety factor, and watch the observer's error
# against it (the panels above), which is how a too-small :math:`\bar d` shows itself.
#
# When the bound is stated from time zero
# ---------------------------------------
# The bound's theorem assumes a smooth disturbance. A disturbance switched on mid-run
# jumps, and with it the error: measured against :math:`2\bar d e^{-\lambda t}` from
# :math:`t = 0` the bound fails right at each switch, and a filter that trusted it would
# under-estimate the disturbance exactly when it changes. The scenario restarts the
# bound's clock whenever a disturbance, :math:`\bar d` or a gain changes (and when the
# robot is dragged); a disturbance that changes abruptly *without* the filter knowing is
# outside what the observer-aided guarantee covers.

lam = metrics["decay_rate"]
from_zero = error_bound(run.t, config.d_bar, lam)
err = run.extras["d_tilde"]
fig, ax = plt.subplots(figsize=(7.5, 3.0), facecolor="white")
ax.semilogy(run.t, np.maximum(err, 1e-4), color="k", lw=1.2, label=r"$\|\tilde d\|$")
ax.semilogy(
    run.t, run.extras["bound"], color=BOUND_COLOR, label="bound, restarted at switches"
)
ax.semilogy(
    run.t,
    np.maximum(from_zero, 1e-4),
    color=BOUND_COLOR,
    ls=":",
    label="bound from t = 0",
)
for t_switch in SWITCHES:
    ax.axvline(t_switch, color=COMPARISON_COLORS[0], lw=0.8, ls="--")
ax.set_ylim(1e-4, 3)
ax.set_xlabel("time (s)")
ax.set_ylabel("error (m/s)")
ax.legend(fontsize=9, loc="upper right")
fig.tight_layout()
print(
    f"rows above the bound: {int(np.sum(err > run.extras['bound']))} with restarts, "
    f"{int(np.sum(err > from_zero))} when stated from t = 0"
)

# %%
# The desktop lab
# ---------------
# The same scenario runs live in a window on your computer::
#
#     cbfdocs play rise-observer
#
# * **drag the robot** to put it somewhere else (the observer follows, its bound
#   restarts); **click** on empty space to move the goal; **drag** an obstacle to move
#   it;
# * **wind / gust / vortex** buttons switch each disturbance on and off while it runs;
# * **sliders**: the observer gains :math:`\alpha, k_d, \beta`, the CBF gain
#   :math:`\gamma` and the bound :math:`\bar d`;
# * **Reset**, **Add obstacle** and **Pause** as their names say;
# * the readouts: status, :math:`\|\hat d\|` and :math:`\|d\|`, whether the CBF is
#   active and how many rows, the error against its bound, the disturbances on.
#
# Below, that window drawn by :class:`cbfdocs.interactive.PlayWindow` while this page
# was built, three seconds into the default run.

spec = get_demo("rise-observer")
window = PlayWindow(spec, spec.make(spec.config_cls()))
window.advance(60)
fig = window.freeze()

# sphinx_gallery_start_ignore
assert underestimate[0.8]["violations"] == 0 and underestimate[0.2]["violations"] > 0
# sphinx_gallery_end_ignore

plt.show()

# %%
# Every table above prints the ``cbfdocs run`` command of each of its rows, and the
# page's main run prints its own (its switches are part of it); add ``--json`` for
# every metric.
#
# .. details:: Differences from CBF Lab
#
#    * **Obstacle colour.** CBF Lab draws the obstacles red, the colour of a violated
#      constraint; here they are gray, so that a red robot shows against them.
#    * **The margin.** CBF Lab writes :math:`\gamma_i(x) = \gamma\max\{B_i(x), 0\}`,
#      which is zero on the safe set and makes the robot retreat from every obstacle
#      (the section above); here :math:`\gamma_i = \gamma B_i`, a class-K function of
#      the barrier.
#    * **The filter.** CBF Lab performs projected updates for one active constraint per
#      step; here the QP over all the robust rows and the input box is solved exactly,
#      and an infeasible QP is a status (the least-violating input is applied) instead
#      of a silent violation.
#    * **The bound.** The stated bound :math:`2\bar d e^{-\lambda t}` fails once the
#      sampled sign term chatters and right after a disturbance is switched on; here the
#      bound restarts at every switch and the filter adds a sampling allowance, and both
#      facts are measured on this page.

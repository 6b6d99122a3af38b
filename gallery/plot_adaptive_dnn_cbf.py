"""
Adaptive deep neural network CBF: online learning and intermittent feedback
===========================================================================

A single integrator :math:`\\dot x = f(x) + u` drives to a goal past three obstacles
while a current it does not know, a river flowing downwards across the middle of the
field, pushes it towards the lower obstacle. A small residual network :math:`\\Phi(x,
\\hat\\theta)` (2 inputs, 16 hidden units, one residual block, 2 outputs: :math:`p =
354` parameters) learns the drift online, without pre-training, from a state-derivative
estimator, by least squares with the gain matrix :math:`\\Gamma`. The nominal input
cancels the learned drift; the safety filter keeps every barrier :math:`B_i(x) = r_i^2 -
\\|x - o_i\\|^2 \\le 0` with one row per obstacle, :math:`\\nabla B_i^\\top(\\Phi + u)
\\le -\\gamma B_i - \\chi_i`, whose margin :math:`\\chi_i` bounds what the network still
gets wrong. From 9 s to 10 s the robot gets no measurement: it runs on an open-loop
prediction with a tightened constraint. The theory is on
:doc:`/theory/adaptive_dnn_cbf`; everything here runs
:class:`cbfdocs.scenarios.adaptive_dnn.AdaptiveDNNScenario`, the same object as
``cbfdocs run adaptive-dnn --json`` and ``cbfdocs play adaptive-dnn``.

.. cbfdocs-explorer:: adaptive-dnn

**Try it.** Press *play*, or drag the time slider. The buttons switch between runs
computed when this page was built: three filters (one that ignores the drift, the
adaptive one, and an oracle that knows the drift) under three unknown drifts (a river
current, a vortex, a sum of Gaussian bumps). Light-blue arrows are the true drift
:math:`f(x)`, pink arrows the learned :math:`\\Phi(x, \\hat\\theta)`: they start out
unrelated (a random initialisation) and align along the robot's path within a few
seconds. The robot is green while the filter is inactive, orange while it modifies the
nominal input (gray arrow) into the filtered one (orange arrow), purple for an
infeasible QP and red for a violated constraint: pick *no model* under the river and
watch it enter the lower obstacle. The readouts are those of the desktop window at the
cursor; under them, the smallest barrier value and the modification over time.
"""

# %%
# How the explorer is made
# ------------------------
# Each combination of the two selectors is one run of 240 steps of 0.05 s, with the
# network learning from its own random initialisation in every run: nine runs, about
# ten seconds of computing. The arrows come from the scenario's workspace grid
# (:func:`~cbfdocs.viz.drift.drift_layers`).
# :meth:`~cbfdocs.viz.explorer.Explorer.publish` writes the runs, quantised, to the data
# file of this page; run outside the site build it writes
# ``adaptive-dnn-explorer.html``, a page that works offline.

import time

import matplotlib.pyplot as plt
import numpy as np

from cbfdocs.cli import run_command
from cbfdocs.interactive import PlayWindow
from cbfdocs.scenarios import get_demo
from cbfdocs.scenarios.adaptive_dnn import AdaptiveDNNConfig, AdaptiveDNNScenario
from cbfdocs.sim import simulate
from cbfdocs.status import SafetyStatus
from cbfdocs.viz.drift import (
    LEARNED_COLOR,
    TRUE_COLOR,
    DriftOverlay,
    animate_adaptive,
    draw_field,
    drift_layers,
    plot_learning_metrics,
)
from cbfdocs.viz.explorer import Explorer, choice
from cbfdocs.viz.panels import plot_min_h
from cbfdocs.viz.scene import SceneRenderer, scene_from_trajectory
from cbfdocs.viz.style import COMPARISON_COLORS
from cbfdocs.viz.thumbnail import save_thumbnail, telling_row

STEPS = 240
explorer = Explorer.from_grid(
    "adaptive-dnn",
    [
        choice(
            "filter",
            {
                "no model": {"filter": "no-model"},
                "adaptive": {"filter": "adaptive"},
                "oracle": {"filter": "oracle"},
            },
            default="adaptive",
        ),
        choice(
            "drift",
            {
                "river": {"drift": "river"},
                "vortex": {"drift": "vortex"},
                "bumps": {"drift": "bumps"},
            },
        ),
    ],
    steps=STEPS,
    overlay=drift_layers,
    view=((-5.5, 5.5), (-3.0, 3.0)),
    title="Adaptive DNN-CBF: filter and unknown drift",
    caption=(
        "The robot does not know the drift pushing it; watch how close it comes to "
        "the obstacles with no model, a learned one and the true one."
    ),
)
explorer.publish()

# %%
# The run
# -------
# The explorer's first view as a video. While feedback is lost (from 9 s to 10 s) the
# view is shaded, the hollow circle is the predicted robot :math:`\hat X` and the dotted
# circle the disc of radius :math:`\bar x` that certainly contains the true one.

config = AdaptiveDNNConfig()
robot = AdaptiveDNNScenario(config)
run = simulate(robot, STEPS)
metrics = robot.metrics(run)
# sphinx_gallery_start_ignore
assert robot.net.n_params == 354 and config.loss == ((9.0, 10.0),)  # as the text says
# sphinx_gallery_end_ignore
anim = animate_adaptive(run, max_frames=100, title="Adaptive DNN-CBF (river drift)")
save_thumbnail(anim, "adaptive_dnn", telling_row(run))
# sphinx_gallery_thumbnail_path = "auto_examples/images/cbfdocs_thumb_adaptive_dnn.png"

# %%
# The run in the middle of its feedback loss, with the path so far. The guaranteed
# window at the start of the loss (the longest loss for which the filter provably always
# has a safe input, at most the 2 s it is asked to certify) and the numbers of the whole
# run:

lost_rows = np.flatnonzero(run.extras["lost"])
middle = int(lost_rows[len(lost_rows) // 2])
fig, ax = plt.subplots(figsize=(7.8, 4.0), facecolor="white")
xlim, ylim = (-5.5, 5.5), (-3.0, 3.0)
renderer = SceneRenderer(ax, xlim, ylim)
overlay = DriftOverlay(ax, xlim, ylim)
renderer.update(scene_from_trajectory(run, middle))
overlay.update(
    run.extras["f_grid"][middle],
    run.extras["phi_grid"][middle],
    True,
    run.extras["x_pred"][middle],
    float(run.extras["x_bar"][middle]),
)
ax.set_title(
    f"t = {run.t[middle]:.2f} s, no feedback; run: min h = {metrics['min_h']:.3f} m², "
    f"violations = {metrics['violations']}",
    fontsize=9,
)
fig.subplots_adjust(left=0.08, right=0.66)
for key in (
    "min_h",
    "violations",
    "time_to_goal",
    "initial_approximation_error",
    "final_approximation_error",
    "final_rms_error",
    "loss_steps",
    "violations_during_loss",
    "guaranteed_loss_window",
    "predictor_bound_violations",
    "estimator_bound_violations",
):
    value = metrics[key]
    print(
        f"{key:28s} {value:.4g}" if isinstance(value, float) else f"{key:28s} {value}"
    )
# sphinx_gallery_start_ignore
assert metrics["violations"] == 0 and metrics["predictor_bound_violations"] == 0
# sphinx_gallery_end_ignore


# %%
# Learning over time
# ------------------
# From the top: the approximation error :math:`\|f(x) - \Phi(x, \hat\theta)\|` at the
# robot (black) and the bound :math:`\bar e` the filter used for it (dashed; it needs
# the estimator's bound, so it is undefined while feedback is lost), and the RMS error
# of :math:`\Phi` over the whole workspace (pink); :math:`\|\hat\theta\|`;
# :math:`\|\Gamma\|` and the forgetting factor :math:`\beta = \beta_0(1 -
# \|\Gamma\|/\kappa_0)`; :math:`\max_i B_i` (safe below 0); the status. The gray band is
# the loss of feedback.
#
# The error at the robot falls by more than two orders of magnitude; the RMS error over
# the workspace only by about half: the network learns the drift *where the robot has
# been*. :math:`\|\Gamma\|` grows with forgetting until it reaches the ceiling
# :math:`\kappa_0`, where :math:`\beta` vanishes: in the directions of parameter space
# that the path never excites the gain only grows, and the forgetting factor is what
# stops it.

fig = plot_learning_metrics(run, title="Adaptive DNN-CBF: learning, safety, status")
err = run.extras["approx_error"]
print(
    f"error at the robot: {err[0]:.3f} m/s at the start, {err[-1]:.2e} m/s at the end "
    f"({err[0] / err[-1]:.0f}x smaller); RMS over the workspace: "
    f"{run.extras['rms_error'][0]:.3f} -> {run.extras['rms_error'][-1]:.3f} m/s; "
    f"largest |Gamma| {metrics['max_gamma_norm']:.1f} (kappa0 = {config.kappa0:g})"
)
# sphinx_gallery_start_ignore
rms = run.extras["rms_error"]
assert err[-1] < 1e-2 * err[0] and 0.3 < rms[-1] / rms[0] < 0.7
assert metrics["max_gamma_norm"] <= config.kappa0
# sphinx_gallery_end_ignore

# %%
# Maps of the drift
# -----------------
# The true drift, the learned one at the start (the He initialisation), after 4 s and at
# the end, and the error at the end. Along the path (black) the error is gone; far from
# it the network extrapolates, and nothing in the data tells it better.

rows = [0, int(np.searchsorted(run.t, 4.0)), len(run) - 1]
points = robot.grid
fig, axes = plt.subplots(
    3, 2, figsize=(7.8, 7.6), facecolor="white", layout="constrained"
)
draw_field(axes[0, 0], points, run.extras["f_grid"][0], TRUE_COLOR, "true drift f(x)")
for ax, k in zip([axes[0, 1], axes[1, 0], axes[1, 1]], rows, strict=True):
    draw_field(
        ax,
        points,
        run.extras["phi_grid"][k],
        LEARNED_COLOR,
        f"learned Φ at t = {run.t[k]:.0f} s",
    )
difference = run.extras["f_grid"][-1] - run.extras["phi_grid"][-1]
draw_field(axes[2, 0], points, difference, "k", "error f − Φ at the end")
for ax in axes.flat[:5]:
    ax.plot(run.x[:, 0], run.x[:, 1], color="k", lw=1.0, label="path")
axes[0, 0].legend(fontsize=9, loc="lower left")
axes[2, 1].axis("off")

# %%
# Three filters, the same drift
# -----------------------------
# ``no-model`` treats the drift as zero (in the nominal input and in the filter);
# ``adaptive`` uses the network and the margin :math:`\chi_i`; ``oracle`` knows
# :math:`f` exactly. The river pushes the robot into the lower obstacle as it passes it:
# the no-model filter lets it in. The adaptive filter is safe and slower than the
# oracle, because its margin also covers what the network might still get wrong. The
# network learns in every run (the last column), but only the adaptive filter uses it.

filters = ("no-model", "adaptive", "oracle")
colors = dict(zip(filters, COMPARISON_COLORS, strict=False))
runs = {}
print(
    f"{'filter':>9s} {'max B (m²)':>10s} {'violations':>10s} {'to goal':>8s} "
    f"{'mean ‖u−u_nom‖':>15s} {'final ‖f−Φ‖':>12s}"
)
for name in filters:
    cfg = AdaptiveDNNConfig(filter=name)
    sim = AdaptiveDNNScenario(cfg)
    traj = simulate(sim, STEPS)
    m = sim.metrics(traj)
    runs[name] = (traj, m)
    arrival = "--" if m["time_to_goal"] is None else f"{m['time_to_goal']:.2f} s"
    print(
        f"{name:>9s} {-m['min_h']:10.3f} {m['violations']:10d} {arrival:>8s} "
        f"{m['mean_modification']:11.3f} m/s {m['final_approximation_error']:12.2e}"
    )
for name in filters:  # --full: every step, as the table ran them (past the goal)
    filter_config = AdaptiveDNNConfig(filter=name)
    command = run_command("adaptive-dnn", filter_config, STEPS, full=True)
    print(f"  {name}: {command}")
# sphinx_gallery_start_ignore
assert runs["no-model"][1]["violations"] > 0
assert runs["adaptive"][1]["violations"] == runs["oracle"][1]["violations"] == 0
assert runs["adaptive"][1]["time_to_goal"] > runs["oracle"][1]["time_to_goal"]
# sphinx_gallery_end_ignore

fig, axes = plt.subplots(
    2,
    1,
    figsize=(8.0, 6.4),
    facecolor="white",
    layout="constrained",
    gridspec_kw={"height_ratios": [1.4, 1]},
)
renderer = SceneRenderer(axes[0], xlim, ylim, legend=False)
renderer.update(scene_from_trajectory(runs["adaptive"][0], 0))
for name in filters:
    traj, m = runs[name]
    axes[0].plot(traj.x[:, 0], traj.x[:, 1], color=colors[name], lw=1.6, label=name)
    plot_min_h(
        axes[1], traj, label=f"{name}: min h = {m['min_h']:.3f} m²", color=colors[name]
    )
axes[0].legend(fontsize=9, loc="upper left", title="filter", title_fontsize=9)
axes[0].set_title("The same river under three safety filters", fontsize=10)
axes[1].set_xlabel("time (s)")
axes[1].set_ylim(-0.6, 3.0)
axes[1].legend(fontsize=9)

# %%
# Gradient-descent knobs, as least-squares knobs
# ----------------------------------------------
# It is tempting to tune a "learning rate", a "weight decay" and "clipping". In the
# least-squares law they are the initial gain :math:`\Gamma(0) = \gamma_0 I`
# (``gain0``), the decay :math:`k_\theta` (``k_theta``) and the projection radius
# (``theta_max``); the forgetting rate :math:`\beta_0` (``beta0``) has no
# gradient-descent counterpart. Each run changes one knob (loss of feedback off, so the
# runs differ only in learning); the table gives the mean error at the robot over the
# first 3 s and over the last 2 s, the final :math:`\|\hat\theta\|`, and the arrival
# time.
#
# * Unlike a gradient step, a large :math:`\Gamma(0)` cannot overshoot to first
#   order: the data term uses the updated gain, so a step shrinks the *linearised*
#   residual and never flips it; the true residual can still reverse slightly through
#   the curvature of :math:`\Phi` (see the theory page). Too *small* a gain is the
#   failure: learning is slow, the margin stays wide, the robot is held back.
# * Weight decay acts through :math:`\Gamma`, which is largest in the directions the
#   data never excite: a strong decay erases those weights (:math:`\|\hat\theta\|`
#   collapses) and biases the fit, so the late error grows with :math:`k_\theta`; a
#   little decay helps.
# * Without forgetting (:math:`\beta_0 = 0`) the gain only shrinks and learning slows
#   down as data accumulate; more forgetting keeps it fast.

studies = {
    "default": {},
    "gain0 = 0.01 (small)": {"gain0": 0.01},
    "gain0 = 10 (large)": {"gain0": 10.0},
    "k_theta = 0": {"k_theta": 0.0},
    "k_theta = 0.05": {"k_theta": 0.05},
    "k_theta = 0.2": {"k_theta": 0.2},
    "beta0 = 0 (no forgetting)": {"beta0": 0.0},
    "beta0 = 5": {"beta0": 5.0},
}
print(
    f"{'run':>26s} {'early ‖f−Φ‖':>12s} {'late ‖f−Φ‖':>11s} {'‖θ̂‖ end':>9s} "
    f"{'to goal':>8s} {'viol':>4s}"
)
study, study_commands = {}, {}
early_rows, late_rows = round(3.0 / config.dt), round(2.0 / config.dt)
for label, change in studies.items():
    study_config = AdaptiveDNNConfig(loss=(), **change)
    study_commands[label] = run_command("adaptive-dnn", study_config, STEPS, full=True)
    sim = AdaptiveDNNScenario(study_config)
    traj = simulate(sim, STEPS)
    m = sim.metrics(traj)
    early = float(np.mean(traj.extras["approx_error"][:early_rows]))
    late = float(np.mean(traj.extras["approx_error"][-late_rows:]))
    study[label] = (early, late, float(traj.extras["theta_norm"][-1]), m)
    arrival = "--" if m["time_to_goal"] is None else f"{m['time_to_goal']:.2f} s"
    print(
        f"{label:>26s} {early:12.3f} {late:11.2e} {study[label][2]:9.2f} "
        f"{arrival:>8s} {m['violations']:4d}"
    )
for label, command in study_commands.items():
    print(f"{label:>26s}: {command}")
# sphinx_gallery_start_ignore
# the bullets above describe these numbers
assert (
    study["gain0 = 0.01 (small)"][0]
    > study["default"][0]
    > study["gain0 = 10 (large)"][0]
)
assert study["gain0 = 0.01 (small)"][3]["time_to_goal"] is None
assert study["k_theta = 0.2"][1] > study["k_theta = 0.05"][1] > study["default"][1]
assert study["k_theta = 0.2"][2] < 0.1 * study["k_theta = 0"][2]
assert (
    study["beta0 = 0 (no forgetting)"][1]
    > study["default"][1]
    > study["beta0 = 5"][0] * 0
)
assert all(entry[3]["violations"] == 0 for entry in study.values())
# sphinx_gallery_end_ignore

# %%
# Width and depth: error against parameter count and cost
# -------------------------------------------------------
# :math:`\Gamma` is :math:`p \times p`, so memory grows like :math:`p^2` and the cost of
# a step too (the update of :math:`\Gamma` dominates beyond a few hundred parameters).
# The errors along the path are small for every size; what grows is the memory and the
# time per step (measured on the machine that built this page, printed below; ``make
# bench`` measures the parts of a step against a plain implementation).

shapes = [(8, 1), (16, 0), (16, 1), (16, 2), (32, 1)]
sizes, errors, costs = [], [], []
print(
    f"{'width x blocks':>14s} {'p':>6s} {'Γ (MB)':>7s} {'ms/step':>8s} "
    f"{'final ‖f−Φ‖':>12s}"
)
for hidden, blocks in shapes:
    sim = AdaptiveDNNScenario(AdaptiveDNNConfig(hidden=hidden, blocks=blocks, loss=()))
    start = time.perf_counter()
    traj = simulate(sim, STEPS)
    cost = (time.perf_counter() - start) / STEPS
    m = sim.metrics(traj)
    sizes.append(m["n_params"])
    errors.append(float(np.mean(traj.extras["approx_error"][-40:])))
    costs.append(1e3 * cost)
    print(
        f"{hidden:>8d} x {blocks:<3d} {m['n_params']:6d} "
        f"{8 * m['n_params'] ** 2 / 1e6:7.2f} "
        f"{1e3 * cost:8.2f} {m['final_approximation_error']:12.2e}"
    )
fig, (ax_e, ax_c) = plt.subplots(
    1, 2, figsize=(7.8, 3.4), facecolor="white", layout="constrained"
)
ax_e.loglog(sizes, errors, "o-", color=LEARNED_COLOR)
ax_e.set(xlabel="parameters p", ylabel="mean ‖f − Φ‖ at the robot,\nlast 2 s (m/s)")
ax_c.loglog(sizes, costs, "o-", color=COMPARISON_COLORS[2])
ax_c.set(xlabel="parameters p", ylabel="time per control step (ms)")
for ax, values in ((ax_e, errors), (ax_c, costs)):
    for (hidden, blocks), p, v in zip(shapes, sizes, values, strict=True):
        ax.annotate(
            f"{hidden}x{blocks}",
            (p, v),
            fontsize=7,
            xytext=(3, 3),
            textcoords="offset points",
        )

# %%
# Loss of feedback against the guaranteed window
# ----------------------------------------------
# Now the loss starts at 6 s, in the middle of the course, next to the obstacles. At
# that moment the state allows a certificate of the length printed below
# (``certifiable``: holding the predicted position stays admissible for that long); the
# filter guarantees the smaller of that and the 2 s it is asked to certify
# (``guaranteed``). Within the guaranteed window every input it applies keeps the
# certificate (``held`` counts the steps where the QP's input would have broken it and
# the hold input was applied instead): zero violations, and the true robot always stays
# within :math:`\bar x` of the prediction. Past it, nothing is guaranteed: the error
# bound keeps growing, the tightened rows become infeasible (purple steps) and the
# filter applies the least-violating input. Here the learned model is accurate, so the
# true robot stays safe; but the longer the loss, the later it arrives, and after the
# longest loss it does not arrive within the run: the disc of uncertainty grows until no
# input keeps it clear of every obstacle.

print(
    f"{'loss (s)':>9s} {'guaranteed':>10s} {'certifiable':>11s} {'held':>5s} "
    f"{'infeasible':>10s} {'violations':>10s} {'to goal':>8s}"
)
durations = (0.5, 0.75, 3.0, 8.0)
losses, loss_commands = {}, []
for duration in durations:
    loss_config = AdaptiveDNNConfig(loss=((6.0, 6.0 + duration),))
    loss_commands.append(run_command("adaptive-dnn", loss_config, 320, full=True))
    sim = AdaptiveDNNScenario(loss_config)
    traj = simulate(sim, 320)
    m = sim.metrics(traj)
    window = m["loss_windows"][0]
    lost = traj.extras["lost"].astype(bool)
    infeasible = int(np.sum(lost & (traj.status == SafetyStatus.INFEASIBLE)))
    arrival = "--" if m["time_to_goal"] is None else f"{m['time_to_goal']:.2f} s"
    print(
        f"{duration:9.2f} {window['guaranteed']:10.2f} {window['certifiable']:11.2f} "
        f"{m['held_steps']:5d} {infeasible:10d} {m['violations_during_loss']:10d} "
        f"{arrival:>8s}"
    )
    losses[duration] = (window, m, infeasible)
for command in loss_commands:
    print(command)
# sphinx_gallery_start_ignore
for duration, (window, m, infeasible) in losses.items():
    if duration <= window["guaranteed"]:  # the certificate's claim
        assert m["violations_during_loss"] == 0 and infeasible == 0
        assert m["predictor_bound_violations"] == 0
    if duration == durations[-1]:  # the prose: infeasible steps, and no arrival
        assert infeasible > 0 and m["time_to_goal"] is None
    assert m["violations_during_loss"] == 0  # the prose: the true robot stays safe here
# sphinx_gallery_end_ignore

# %%
# A second, classic case: adaptive cruise control
# ------------------------------------------------
# The preset :class:`cbfdocs.scenarios.adaptive_cruise.AdaptiveCruise` is the adaptive
# cruise control problem of Ames, Grizzle and Tabuada (CDC 2014): a car of 1650 kg with
# the rolling resistance :math:`F_r = 0.1 + 5v + 0.25v^2` N follows a lead car at 14 m/s
# and would like to drive at 24 m/s, keeping the time headway :math:`z \ge 1.8\,v` with
# the braking-aware barrier of the theory page (it reserves the gap the car still
# loses while braking within its force bound, so the QP is feasible at every safe
# state). The same network machinery learns the resistance :math:`f(v) = -F_r(v)/m`
# online (a network with one input and one output). Here the unknown drift brakes the
# car, so ignoring it is on the safe side: all three filters keep the headway, and the
# learned model converges to the true resistance while the car first speeds up, then
# brakes to follow the lead car at the headway. Each row is a
# ``cbfdocs run adaptive-cruise`` run (:func:`cbfdocs.cli.run_config`), which stops at
# its ``duration`` (10 s); the command printed under the table gives the same numbers.

from cbfdocs.cli import run_config
from cbfdocs.scenarios.adaptive_cruise import AdaptiveCruiseConfig

acc_runs = {
    name: run_config("adaptive-cruise", AdaptiveCruiseConfig(filter=name))
    for name in filters
}
print(
    f"{'filter':>9s} {'min h (m)':>9s} {'min z/v (s)':>11s} {'final v':>8s} "
    f"{'final |f−Φ|':>12s}"
)
for name, m in acc_runs.items():
    print(
        f"{name:>9s} {m['min_h']:9.3f} {m['min_time_headway']:11.3f} "
        f"{m['final_speed']:6.2f} m/s {m['final_approximation_error']:9.2e} m/s²"
    )
for m in acc_runs.values():
    print(m["command"])
m = acc_runs["adaptive"]
traj = m["_trajectory"]
# sphinx_gallery_start_ignore
assert all(m_["violations"] == 0 for m_ in acc_runs.values())
assert all(m_["stopped"] == "duration" for m_ in acc_runs.values())
assert m["final_approximation_error"] < 0.1 * m["initial_approximation_error"]
assert m["in_operating_range"]  # the stated bounds apply
# sphinx_gallery_end_ignore

fig, axes = plt.subplots(
    3, 1, figsize=(7.5, 6.4), sharex=True, facecolor="white", layout="constrained"
)
axes[0].plot(traj.t, traj.x[:, 0], color=COMPARISON_COLORS[0], label="speed v")
axes[0].axhline(14.0, color="k", ls=":", lw=1, label="lead car")
axes[0].axhline(24.0, color="#7f7f7f", ls="--", lw=1, label="desired")
axes[0].set_ylabel("speed (m/s)")
axes[0].legend(fontsize=9, ncol=3)
axes[1].plot(
    traj.t, traj.h[:, 0], color=COMPARISON_COLORS[0], label="barrier h (braking)"
)
axes[1].axhline(
    0.0, color=SafetyStatus.VIOLATED.color, ls=":", lw=1, label="safety limit"
)
axes[1].set_ylabel("headway barrier (m)")
axes[1].legend(fontsize=9)
axes[2].semilogy(
    traj.t,
    np.maximum(traj.extras["approx_error"], 1e-7),
    color="k",
    label="|f − Φ| (learned resistance)",
)
axes[2].semilogy(
    traj.t,
    np.maximum(traj.extras["e_bar"], 1e-7),
    color="#7f7f7f",
    ls="--",
    label="bound the filter used",
)
axes[2].set_ylabel("error (m/s²)")
axes[2].set_xlabel("time (s)")
axes[2].legend(fontsize=9)

# %%
# The desktop lab
# ---------------
# The same scenario runs live in a window on your computer. After ``pip install`` (or
# ``make venv`` in a checkout), open it with::
#
#     cbfdocs play adaptive-dnn
#
# * **click** on empty space: move the goal there; **drag** an obstacle to move it;
# * **drift buttons** (vortex, river, bumps, teacher): switch each unknown drift on or
#   off while the network learns;
# * **cut feedback**: lose the feedback now (the predictor and the tightened rows take
#   over), then **restore feedback**; a scheduled loss shows as "lost since" with the
#   window guaranteed for it;
# * **width**, **blocks**, **Rebuild**: choose a network shape and start it afresh from
#   its seed (up to 5,000 parameters, 64 wide with one block: beyond that a step takes
#   about a second, and ``cbfdocs run`` is the place for it);
# * **sliders**: the least-squares knobs :math:`\gamma_0` (``gain0``),
#   :math:`k_\theta`, :math:`\beta_0`, the projection radius and the CBF gain
#   :math:`\gamma`;
# * **Reset**, **Add obstacle**, **Pause** as in the other demos.
#
# The picture below is that window, drawn by the same class
# (:class:`cbfdocs.interactive.PlayWindow`) while this page was built, three seconds
# into the default run.

spec = get_demo("adaptive-dnn")
window = PlayWindow(spec, spec.make(spec.config_cls()))
window.advance(60)
fig = window.freeze()

# sphinx_gallery_start_ignore
assert len(explorer.runs) == 9
# sphinx_gallery_end_ignore

# %%
# The cruise control preset has a window of its own::
#
#     cbfdocs play adaptive-cruise
#
# It draws the lane from above in the ego car's frame: the ego car at 0, coloured by its
# status, the lead car at the gap :math:`z`, and ahead of the ego car the gap the
# barrier requires, :math:`T_h v` plus the braking reserve, in the same colour;
# :math:`h` is the stretch of lane between that region and the lead car. The view ends
# 135 m ahead: a faster lead car drives out of it, and the road's right edge then says
# how far ahead it is (as the gap readout does).
#
# * **click** or **drag** on the road: put the lead car at that gap, as a car cutting
#   in. Inside the required gap the car is already unsafe (red): the QP is infeasible
#   while no braking within :math:`0.3\,mg` makes :math:`\dot h \ge -\gamma h`, the
#   fallback brakes at the bound, and the car is safe again once the gap is back;
# * **sliders**: the CBF gain :math:`\gamma`, the time headway :math:`T_h`, the lead
#   car's speed :math:`v_L` and the initial least-squares gain :math:`\gamma_0`
#   (``gain0``);
# * **filter**: no model, adaptive, oracle; **Reset** and **Pause**.
#
# The readouts are the status, speed, gap, :math:`h`, the true resistance
# :math:`F_r(v)` and the learned one, :math:`-m\Phi(v, \hat\theta)`. Below, the
# window on the adaptive run of the table, at its end: following the lead car at the
# headway, the filter modifying the nominal input.

acc_window = PlayWindow(get_demo("adaptive-cruise"), acc_runs["adaptive"]["_scenario"])
fig = acc_window.freeze()

# %%
# Rerun any of this from the shell. A loss of feedback longer than the filter can
# guarantee, starting next to the obstacles at 6 s (the robot is still far from the goal
# when the loss ends, so the whole loss is run):

long_loss = run_config("adaptive-dnn", AdaptiveDNNConfig(loss=((6.0, 8.0),)))
print(long_loss["command"], "--json")
print(
    f"{long_loss['loss_steps']} steps without feedback, "
    f"{long_loss['violations_during_loss']} violated; guaranteed window "
    f"{long_loss['guaranteed_loss_window']:.2f} s; "
    f"goal at {long_loss['time_to_goal']:.2f} s"
)
# sphinx_gallery_start_ignore
assert long_loss["loss_steps"] == 40 and long_loss["guaranteed_loss_window"] < 2.0
assert long_loss["time_to_goal"] > 8.0  # the loss is over before the robot arrives
# sphinx_gallery_end_ignore

# %%
# Or the teacher network (a drift the learner can represent exactly) and the cruise
# control preset behind a faster lead car::
#
#     cbfdocs run adaptive-dnn --set drift=teacher --set drift_speed=2 --json
#     cbfdocs run adaptive-cruise --set v_lead=20 --json
#
# .. details:: Differences from CBF Lab
#
#    * **The learning law.** CBF Lab trains the network by gradient descent with a
#      learning rate, weight decay and clipping; here it is the least-squares law of
#      the adaptive DNN-CBF (a gain matrix :math:`\Gamma` propagated in its Riccati
#      form, forgetting, decay and a projection), whose knobs are mapped to CBF Lab's
#      above.
#    * **The bound on the network.** A hard cap on :math:`\|\Phi\|` has no Jacobian
#      where it acts; here it is a smooth saturation, so the parameter Jacobian the law
#      needs exists everywhere.
#    * **The margin.** The constraint's margin :math:`\chi_i` is computed from stated
#      bounds (on the drift, the estimator and the network's error), not tuned, and the
#      guaranteed window of a feedback loss is computed and reported, not assumed.
#    * **Colours.** The filters are compared in colours that are not the robot's
#      status colours.

plt.show()

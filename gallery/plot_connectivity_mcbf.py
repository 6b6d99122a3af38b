"""
Multi-agent connectivity: a matrix CBF against the scalar λ₂ CBF
=================================================================

.. cbfdocs-explorer:: connectivity

**Try it.** Press *play*, or drag the time slider: the leader (dark rim) pulls away
and the filter makes the others follow so that the blue edges (wider for a larger
weight) never leave the team disconnected; the dotted circle is the leader's range
:math:`R`. The buttons switch between runs computed when this page was built: the
filter (the exact matrix CBF, the scalar :math:`\\lambda_2` CBF, or the tempting
one-step eigen-gradient correction), the gain :math:`c_\\alpha` and the margin
:math:`\\delta` of the matrix inequality. With the authors' :math:`\\delta = 0` the
sampled run dips about :math:`10^{-4}` below :math:`\\varepsilon` (a red stretch,
explained under "The three filters on the same run" below); :math:`\\delta = 0.01`
removes it. The plots
under the scene are :math:`\\lambda_2` and :math:`\\lambda_3` of the graph Laplacian
against the margin :math:`\\varepsilon`, the smallest distance between two agents
against :math:`2r`, and how much the input jumps from one step to the next.

Five single integrators :math:`\\dot x_i = u_i` share a communication graph: agents
closer than :math:`R` are linked by an edge of weight :math:`a_{ij} = \\exp((1 -
d_{ij}^2/R^2)^2) - 1`, which fades to zero with zero slope at :math:`d_{ij} = R`. The
team is connected while the second-smallest eigenvalue :math:`\\lambda_2` of the
weighted Laplacian :math:`L(x)` is positive. The matrix CBF keeps
:math:`H(x) = L(x) + \\mathbf 1 \\mathbf 1^\\top - \\varepsilon I \\succeq 0`, which is
exactly :math:`\\lambda_2 \\ge \\varepsilon`, through the linear matrix inequality
:math:`\\dot H + c_\\alpha H \\succeq \\delta I` in the stacked input, solved exactly
(:func:`cbfdocs.connectivity.mcbf_filter`) together with the pairwise collision rows.
Theory: :doc:`/theory/connectivity_mcbf`. Everything runs
:class:`cbfdocs.scenarios.connectivity.ConnectivityScenario` through
:func:`cbfdocs.sim.simulate`, as ``cbfdocs run connectivity --json`` does.
"""

# %%
# How the explorer is made
# ------------------------
# The scenario is the example of the matrix CBF authors (Ong et al., 2025): a leader,
# agent 0, tracks :math:`g_0(t) = \tfrac12(1 - \cos(2\pi t/10))\,(1, -1)` m with its
# input pinned to the nominal one, while the four others want to stay where they
# started. Only the filter makes them follow. Three filters and two gains make six
# runs of 1,000 steps.

import time

import matplotlib.pyplot as plt
import numpy as np

from cbfdocs.cli import run_command
from cbfdocs.connectivity import edge_weights
from cbfdocs.interactive import PlayWindow
from cbfdocs.scenarios import get_demo
from cbfdocs.scenarios.connectivity import (
    ONG2025_PRESET,
    ConnectivityConfig,
    ConnectivityScenario,
    input_jumps,
    multiplicity_instants,
)
from cbfdocs.sim import simulate
from cbfdocs.viz.explorer import Explorer, choice, config_choice, numeric
from cbfdocs.viz.network import explorer_network
from cbfdocs.viz.style import COMPARISON_COLORS
from cbfdocs.viz.thumbnail import save_thumbnail, telling_row

FILTERS = ("mcbf", "scalar-lambda2", "eigen-step")
NAMES = {
    "mcbf": "matrix CBF",
    "scalar-lambda2": "scalar λ2 CBF",
    "eigen-step": "eigen-step",
}
COLORS = dict(zip(FILTERS, COMPARISON_COLORS[:3], strict=True))

explorer = Explorer.from_grid(
    "connectivity",
    [
        config_choice(
            ConnectivityConfig, "filter", label="filter", default="mcbf", labels=NAMES
        ),
        numeric("c_alpha", [3.0, 10.0], label="gain c_α (1/s)", default=3.0),
        choice(
            "margin",
            {
                "δ = 0.01": {"delta": 0.01},
                "δ = 0, the authors' (a 10⁻⁴ dip)": {"delta": 0.0},
            },
            label="LMI margin δ",
        ),
    ],
    base=ONG2025_PRESET,
    steps=1000,
    overlay=explorer_network,
    title="Connectivity: the leader pulls, the filter keeps the team connected",
    caption=(
        "Watch the edges: the filter moves the followers so that λ₂, the team's "
        "connectivity, never drops below ε."
    ),
)
explorer.publish()

# %%
# The authors' example, filtered by the matrix CBF
# ------------------------------------------------
# The blue segments are the edges, thicker and darker for larger weights; the dotted
# circle is the leader's communication disc of radius :math:`R = 1.3` m. Agents are
# coloured by status: green while the filter leaves the input alone, orange while it
# changes it, red while :math:`\lambda_2 < \varepsilon`. The short red stretch is real:
# with the authors' gains (no margin, :math:`\delta = 0`) the sampled run lets
# :math:`\lambda_2` slip about :math:`10^{-4}` below :math:`\varepsilon` (explained
# below). The runs below are the explorer's, at :math:`c_\alpha = 3`, the authors' gain.

AUTHORS_MARGIN = 1  # the explorer's runs with the authors' delta = 0
runs = {
    name: explorer.runs[(FILTERS.index(name), 0, AUTHORS_MARGIN)].trajectory
    for name in FILTERS
}
scenario = ConnectivityScenario(ConnectivityConfig(**ONG2025_PRESET))
anim = scenario.animation(
    runs["mcbf"], max_frames=100, title="Matrix CBF: the leader pulls, the team follows"
)
save_thumbnail(anim, "connectivity", telling_row(runs["mcbf"]))
# sphinx_gallery_thumbnail_path = "auto_examples/images/cbfdocs_thumb_connectivity.png"
metrics = {}
for name, traj in runs.items():
    config = ConnectivityConfig(**{**ONG2025_PRESET, "filter": name})
    metrics[name] = ConnectivityScenario(config).metrics(traj)
m = metrics["mcbf"]
print(
    f"min λ2 {m['min_lambda2']:.5f} (ε = 0.1), min distance {m['min_distance']:.4f} m"
)
print("λ2 and λ3 meet at t =", ", ".join(f"{t:.2f}" for t in m["lambda_meetings"]), "s")

# %%
# The spectrum: where λ2 and λ3 meet
# ----------------------------------
# The three smallest nonzero eigenvalues of :math:`L` over the run. At the gray
# vertical lines :math:`\lambda_2` and :math:`\lambda_3` meet (their gap has a local
# minimum below :math:`10^{-3}`). There :math:`\lambda_2` has no gradient, and the
# scalar CBF's row :math:`v_2^\top (\partial L/\partial x) v_2\,u \ge
# -c_\alpha(\lambda_2 - \varepsilon)` depends on which unit vector of the
# two-dimensional eigenspace the eigensolver returns. The matrix CBF asks the whole
# matrix :math:`\dot H + c_\alpha H` to stay positive semidefinite, which covers both
# eigenvectors at once.


def spectrum_panel(ax, traj, title):
    lam = traj.extras["lambda"]
    for k, color in zip(range(3), (COLORS["mcbf"], "#bcbd22", "#56b4e9"), strict=True):
        ax.plot(traj.t, lam[:, k], color=color, lw=1.4, label=f"λ{k + 2}")
    ax.axhline(0.1, color="#222222", ls="--", lw=1.0, label="ε = 0.1")
    gap = lam[:, 1] - lam[:, 0]
    for t_meet in multiplicity_instants(traj.t, gap):
        ax.axvline(t_meet, color="#999999", lw=0.8, alpha=0.6)
    ax.set_ylim(0.0, 1.2)
    ax.set_ylabel("eigenvalue of L (1)")
    ax.set_title(title, fontsize=10)


fig, axes = plt.subplots(2, 1, figsize=(7.5, 5.6), sharex=True, facecolor="white")
spectrum_panel(axes[0], runs["mcbf"], "matrix CBF")
spectrum_panel(axes[1], runs["scalar-lambda2"], "scalar λ2 CBF")
axes[0].legend(fontsize=9, loc="upper right", ncol=4)
axes[1].set_xlabel("time (s)")
fig.tight_layout()

# %%
# The inputs, and how much they jump
# ----------------------------------
# Top: every input component of the four followers (the leader's is its nominal
# input). Bottom: :math:`\|u(t + \Delta t) - u(t)\|` of the stacked input, on a linear
# scale. Where the eigenvalues meet, the scalar CBF's input jumps from one step to the
# next: that is the chatter. The matrix CBF's input is a continuous function of the
# state, so its steps go to zero with :math:`\Delta t` (the sweep below measures how
# fast).

fig, axes = plt.subplots(3, 1, figsize=(7.5, 7.0), sharex=True, facecolor="white")
for ax, name in zip(axes[:2], ("mcbf", "scalar-lambda2"), strict=True):
    traj = runs[name]
    followers = traj.u[:-1, 1:, :].reshape(len(traj) - 1, -1)
    ax.plot(traj.t[:-1], followers, color=COLORS[name], lw=0.7, alpha=0.8)
    ax.set_ylabel("u components (m/s)")
    ax.set_title(f"{NAMES[name]}: follower inputs", fontsize=10)
for name in ("scalar-lambda2", "mcbf"):
    traj = runs[name]
    axes[2].plot(
        traj.t[1:-1], input_jumps(traj), color=COLORS[name], lw=1.0, label=NAMES[name]
    )
axes[2].set_ylabel("‖u(t+Δt) − u(t)‖ (m/s)")
axes[2].set_xlabel("time (s)")
axes[2].legend(fontsize=9, loc="upper left")
fig.tight_layout()

# %%
# Distance between agents
# -----------------------
# Every filter carries the pairwise collision rows :math:`2(x_i - x_j)^\top(u_i - u_j)
# \ge -\alpha h_{ij}` with :math:`h_{ij} = \|x_i - x_j\|^2 - (2r)^2`. The exact filters
# keep them; the eigen-step takes one step along the gradient of the smallest
# eigenvalue of one block-diagonal matrix holding both conditions, and so corrects
# only the condition that is worst at the nominal input.

fig, ax = plt.subplots(figsize=(7.5, 3.2), facecolor="white")
for name in FILTERS:
    traj = runs[name]
    ax.plot(traj.t, traj.extras["min_distance"], color=COLORS[name], label=NAMES[name])
ax.axhline(0.5, color="#222222", ls="--", lw=1.0, label="2r = 0.5 m")
ax.set_xlabel("time (s)")
ax.set_ylabel("min distance (m)")
ax.legend(fontsize=9, loc="lower left", ncol=2)
fig.tight_layout()

# %%
# The three filters on the same run
# ---------------------------------
# Steps with :math:`\lambda_2 < \varepsilon` count states beyond a rounding tolerance
# of :math:`10^{-9}`; the jump and the total variation are the largest and the summed
# :math:`\|u(t + \Delta t) - u(t)\|`; "LMI broken" counts applied inputs that break
# :math:`\dot H + c_\alpha H \succeq 0`. The time per step is the filter alone, measured
# over 200 steps on this machine.


def time_per_step(name, steps=200):
    agents = ConnectivityScenario(
        ConnectivityConfig(**{**ONG2025_PRESET, "filter": name})
    )
    start = time.perf_counter()
    simulate(agents, steps)
    return (time.perf_counter() - start) / steps


print(
    f"{'filter':>15s} {'min λ2':>8s} {'λ2<ε':>5s} {'max jump':>9s} {'TV':>7s} "
    f"{'infeas':>6s} {'LMI broken':>10s} {'min dist':>8s} {'ms/step':>7s}"
)
for name in FILTERS:
    m = metrics[name]
    print(
        f"{name:>15s} {m['min_lambda2']:8.4f} {m['connectivity_violations']:5d} "
        f"{m['max_input_jump']:9.4f} {m['input_total_variation']:7.2f} "
        f"{m['infeasible_steps']:6d} {m['lmi_violated_steps']:10d} "
        f"{m['min_distance']:8.4f} {time_per_step(name) * 1e3:7.2f}"
    )
for name in FILTERS:
    config = ConnectivityConfig(**{**ONG2025_PRESET, "filter": name})
    print(run_command("connectivity", config))

# %%
# With the authors' :math:`\delta = 0`, the matrix CBF's :math:`\lambda_2` dips below
# :math:`\varepsilon` by about :math:`10^{-4}`: the condition :math:`\dot H + c_\alpha H
# \succeq 0` is a statement about the continuous-time derivative, and an Euler step of
# 0.01 s follows the curved :math:`\lambda_2(x)` only to first order. A margin
# :math:`\delta > 0` absorbs it; the page's other runs use :math:`\delta = 0.01`:

margin = ConnectivityScenario(ConnectivityConfig(**{**ONG2025_PRESET, "delta": 0.01}))
margin_metrics = margin.metrics(simulate(margin, 1000, until=margin.at_goal))
print(
    f"delta = 0.01: min λ2 {margin_metrics['min_lambda2']:.5f}, steps with λ2 < ε "
    f"{margin_metrics['connectivity_violations']}"
)

# %%
# Smaller steps: the matrix CBF's jumps shrink, the scalar CBF's do not
# ---------------------------------------------------------------------
# The largest input jump over the same run at three step lengths. A filter whose
# input is a continuous function of the state has jumps that go to zero with
# :math:`\Delta t` (continuity, proved on :doc:`/theory/connectivity_mcbf`); jumps of
# order :math:`\Delta t` need a Lipschitz filter, which that page does not prove for
# this LMI, so the halving below is a measurement. The scalar CBF's row switches
# between eigenvectors at the meetings, whatever the step.

steps_dt = (0.02, 0.01, 0.005)
sweep = {name: [] for name in ("mcbf", "scalar-lambda2")}
for name in sweep:
    for dt in steps_dt:
        if dt == 0.01:
            sweep[name].append(metrics[name]["max_input_jump"])
            continue
        config = ConnectivityConfig(**{**ONG2025_PRESET, "filter": name, "dt": dt})
        agents = ConnectivityScenario(config)
        run = simulate(agents, round(10.0 / dt), until=agents.at_goal)
        sweep[name].append(agents.metrics(run)["max_input_jump"])
fig, ax = plt.subplots(figsize=(6.5, 3.6), facecolor="white")
for name, jumps in sweep.items():
    ax.plot(steps_dt, jumps, "o-", color=COLORS[name], label=NAMES[name])
    print(
        f"{name:>15s}: "
        + ", ".join(f"dt={d}: {j:.4f}" for d, j in zip(steps_dt, jumps, strict=True))
    )
ax.set_xscale("log")
ax.set_yscale("log")
ax.set_xlabel("time step Δt (s)")
ax.set_ylabel("max ‖u(t+Δt) − u(t)‖ (m/s)")
ax.legend(fontsize=9)
ax.grid(True, which="both", alpha=0.3)
fig.tight_layout()

# %%
# Try this
# --------
# Free play: ``n`` agents start in a cluster and head for waypoints spread far apart,
# so that only the filter keeps them in one network. A smaller range :math:`R` holds
# them closer; a larger :math:`c_\alpha` lets :math:`\lambda_2` approach the margin
# faster (less conservative), a larger :math:`\varepsilon` keeps a stiffer network;
# more agents make a larger SDP.

cases = {
    "default (6 agents)": {},
    "R = 1.0": {"R": 1.0},
    "c_α = 10, ε = 0.3": {"c_alpha": 10.0, "eps": 0.3},
    "12 agents": {"n": 12},
}
print(f"{'case':>20s} {'min λ2':>8s} {'λ2<ε':>5s} {'min dist':>8s} {'edges':>5s}")
fig, axes = plt.subplots(1, 4, figsize=(7.8, 2.8), facecolor="white")
free_metrics = {}
for ax, (label, change) in zip(axes, cases.items(), strict=True):
    config = ConnectivityConfig(**change)
    agents = ConnectivityScenario(config)
    run = simulate(agents, 300, until=agents.at_goal)
    fm = free_metrics[label] = agents.metrics(run)
    print(
        f"{label:>20s} {fm['min_lambda2']:8.4f} {fm['connectivity_violations']:5d} "
        f"{fm['min_distance']:8.4f} {fm['min_edges']:5d}   "
        f"{run_command('connectivity', config)}"
    )
    final = run.x[-1]
    weights, _ = edge_weights(final, config.R)
    for i, j in zip(*np.nonzero(np.triu(weights, k=1)), strict=True):
        ax.plot(*final[[i, j]].T, color=COLORS["mcbf"], lw=0.6, alpha=0.5)
    ax.plot(*agents.goals.T, "x", color="#222222", ms=4)
    ax.plot(*final.T, "o", color=COLORS["mcbf"], ms=4)
    ax.set_title(label, fontsize=9, pad=3)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
axes[0].plot([], [], "x", color="#222222", label="waypoint")
axes[0].plot([], [], "o", color=COLORS["mcbf"], label="agent at the end (3 s)")
axes[0].plot([], [], color=COLORS["mcbf"], lw=0.6, label="edge")
fig.legend(fontsize=9, loc="lower center", ncol=3)
fig.subplots_adjust(left=0.01, right=0.99, bottom=0.16, top=0.88, wspace=0.08)

# %%
# The desktop lab
# ---------------
# The same scenario runs live in a window on your computer::
#
#     cbfdocs play connectivity
#
# * **click** on empty space: move the leader's waypoint there;
# * **drag** an agent: put it anywhere, even out of range (the team is then
#   disconnected: red, and the filter reports infeasible and stops everyone);
# * **sliders**: :math:`R`, :math:`c_\alpha`, :math:`\varepsilon` and the number of
#   agents (a new number starts a new cluster);
# * **filter**: the matrix CBF, the scalar :math:`\lambda_2` CBF or the eigen-step;
# * the readouts show :math:`\lambda_2`, :math:`\lambda_3`, the edge count and the
#   smallest distance, live.
#
# The picture below is that window, drawn by the same class
# (:class:`cbfdocs.interactive.PlayWindow`) while this page was built, two seconds into
# the default free-play run.

spec = get_demo("connectivity")
window = PlayWindow(spec, spec.make(spec.config_cls()))
window.advance(200)
fig = window.freeze()

# sphinx_gallery_start_ignore
# The prose above states these; the page fails to build if they stop being true.
assert len(explorer.runs) == 12
mc, sc, es = (metrics[name] for name in FILTERS)
assert mc["infeasible_steps"] == 0 and mc["collision_violations"] == 0
assert 0.0998 < mc["min_lambda2"] < 0.1 and mc["min_distance"] >= 0.5
assert margin_metrics["connectivity_violations"] == 0
assert (
    sc["connectivity_violations"] > 100
    and sc["max_input_jump"] > 5 * mc["max_input_jump"]
)
assert es["lmi_violated_steps"] > 100 and es["collision_violations"] > 0
assert sweep["mcbf"][2] < 0.7 * sweep["mcbf"][0]
assert min(sweep["scalar-lambda2"]) > 5 * max(sweep["mcbf"])
assert all(f["connectivity_violations"] == 0 for f in free_metrics.values())
assert all(f["collision_violations"] == 0 for f in free_metrics.values())
# sphinx_gallery_end_ignore

plt.show()

# %%
# Rerun any of this from the shell, for example the scalar CBF on the authors' example::
#
#     cbfdocs run connectivity --set scenario=ong2025 --set n=5 --set delta=0 \
#         --set u_max=off --set filter=scalar-lambda2 --json
#
# .. details:: Differences from CBF Lab
#
#    * **The barrier.** CBF Lab writes :math:`H = L + (\varepsilon/p)\mathbf 1\mathbf
#      1^\top - \varepsilon I`. Since :math:`L\mathbf 1 = 0`, that matrix has the
#      eigenvalue :math:`p \cdot \varepsilon/p - \varepsilon = 0` along
#      :math:`\mathbf 1` at every state, so :math:`\dot H + c_\alpha H \succeq \delta I`
#      is infeasible for every :math:`\delta > 0` and has no strictly feasible input at
#      :math:`\delta = 0`.
#      Here :math:`H = L + \mathbf 1 \mathbf 1^\top - \varepsilon I` (as in the authors'
#      code), whose eigenvalue along :math:`\mathbf 1` is :math:`N - \varepsilon > 0`,
#      so :math:`H \succeq 0` is exactly :math:`\lambda_2 \ge \varepsilon`.
#    * **The projection.** CBF Lab projects the nominal input with one step along the
#      gradient of the smallest eigenvalue. That step lands where the linearisation of
#      :math:`\lambda_{\min}` is zero, not where the LMI holds: in the run above it
#      leaves the LMI broken at most steps and lets agents collide. Here the LMI is
#      solved exactly as a small semidefinite program; the eigen-step is kept as
#      ``filter=eigen-step`` for this comparison.
#    * **"Smooth, chatter-free controls".** This holds for the exact matrix CBF filter,
#      whose input is continuous in the state, and it is measured above: its input jumps
#      shrink with the step. It is not a property of the eigen-gradient correction.
#    * **The collision distance.** The authors' code keeps :math:`2.5 r = 0.625` m
#      between agents; here agents keep :math:`2r = 0.5` m
#      (``--set r_collision=0.3125`` gives their distance).

"""
Multi-robot herding: dogs that keep sheep out of a zone
=======================================================

The sheep are not ours to control: each one walks towards the centre of a protected
disc :math:`P` and flees every dog with an inverse-square repulsion. The dogs are single
integrators with a speed box, and one QP over all their velocities keeps every sheep
out of :math:`P`. A dog's velocity reaches a sheep's position only through the sheep's
velocity, so the zone barrier :math:`h_i = \\|x_i - x_P\\|^2 - R_P^2` has relative
degree 2 in the dogs' input, and each row is a high-order CBF row (the rows of the
double integrator, with the sheep's velocity in place of :math:`v`). The same QP
keeps every dog at least :math:`d_{\\min}` from every sheep and :math:`d_{safe}` from
the other dogs.

.. cbfdocs-explorer:: herding

**Try it.** Press *play*, or drag the time slider. The sliders switch between runs
computed when this page was built: the number of dogs (dark rim), the number of sheep
and the dogs' speed box :math:`u_{\\max}`. The gray disc is :math:`P`, the dashed circle
the margin the QP keeps. A dog is green while its nominal input (zero: it waits) is
kept, orange while the QP moves it, purple when the QP has no solution (then every dog
stops); a sheep turns red inside :math:`P`. Under the scene: the smallest distance of
a sheep to :math:`P`, the breaches so far, the dogs' modification and the active zone
rows.

The theory is on :doc:`/theory/herding`; everything here runs
:class:`cbfdocs.scenarios.herding.HerdingScenario` through :func:`cbfdocs.sim.simulate`,
the same loop as ``cbfdocs run herding --json``.
"""

# %%
# How the explorer is made
# ------------------------
# Two to five sheep, one or two dogs and two speed boxes: sixteen runs of 15 s.

import matplotlib.pyplot as plt
import numpy as np

from cbfdocs.cli import run_command
from cbfdocs.interactive import PlayWindow
from cbfdocs.scenarios import get_demo
from cbfdocs.scenarios.herding import HerdingConfig, HerdingScenario, success_rate
from cbfdocs.sim import simulate
from cbfdocs.status import SafetyStatus
from cbfdocs.viz import animate
from cbfdocs.viz.explorer import Explorer, numeric
from cbfdocs.viz.herding import explorer_herd, herd_overlay
from cbfdocs.viz.report import metrics_table
from cbfdocs.viz.style import COMPARISON_COLORS
from cbfdocs.viz.thumbnail import save_thumbnail, telling_row

explorer = Explorer.from_grid(
    "herding",
    [
        numeric("n_dogs", [1, 2], label="dogs", default=2),
        numeric("n_sheep", [2, 3, 4, 5], label="sheep", default=4),
        numeric("u_max", [0.5, 1.0], label="speed box u_max (m/s)", default=1.0),
    ],
    steps=300,
    overlay=explorer_herd,
    title="Herding: dogs, sheep and the dogs' speed box",
    caption=(
        "The dogs (dark rim) move only when a sheep heads for the gray zone; count "
        "how many sheep two dogs can hold."
    ),
)
explorer.publish()

# %%
# Two dogs hold four sheep
# ------------------------
# The default run: the sheep start in a cluster 2.5 m beyond the edge of :math:`P` in a
# seeded random direction, the dogs on a ring just outside it. The dogs' nominal input
# is zero, so every move they make is the QP's: they wait until a zone row becomes
# active, then step between the sheep and the zone.

# In the videos the sheep are drawn in blue over their status disc (a red rim: inside
# :math:`P`), and each dog carries a dotted circle of radius :math:`\sqrt{k_r/s_g}`:
# inside it, that dog alone pushes a sheep faster than the sheep's pull towards its
# goal.


config = HerdingConfig()
herd = HerdingScenario(config)
run = simulate(herd, steps=300)
metrics = herd.metrics(run)
reach = herd.reach()  # √(k_r/s_g), drawn round each dog
anim = animate(
    run,
    max_frames=80,
    title="Protect: 2 dogs, 4 sheep",
    overlay=herd_overlay(run, config.n_dogs, reach),
)
save_thumbnail(anim, "herding", telling_row(run))
# sphinx_gallery_thumbnail_path = "auto_examples/images/cbfdocs_thumb_herding.png"
print(
    metrics_table(
        metrics,
        (
            "breaches",
            "min_zone_distance",
            "infeasible_steps",
            "min_herder_distance",
            "min_dog_distance",
        ),
    )
)

# %%
# Over time
# ---------
# Each sheep's distance to :math:`P` (it settles on the margin the QP keeps, 0.05 m),
# the breaches so far, how far the QP moves the dogs from their nominal input, and how
# many zone rows are active.

BLUE, BROWN, BLACK = COMPARISON_COLORS[:3]
fig, axes = plt.subplots(4, 1, figsize=(7.5, 8.0), sharex=True, facecolor="white")
distance = run.extras["zone_distance"]
for i in range(distance.shape[1]):
    color = COMPARISON_COLORS[i % 4]
    axes[0].plot(run.t, distance[:, i], color=color, label=f"sheep {i}")
axes[0].axhline(0.0, color=BLACK, linestyle="--", linewidth=1.0, label="edge of P")
axes[0].set_ylabel("distance to P (m)")
axes[1].step(run.t, np.cumsum(run.extras["breaches"]), color=BLACK, label="breaches")
axes[1].set_ylabel("breaches (total)")
axes[2].plot(run.t, run.extras["dog_modification"], color=BROWN, label="‖u − u_nom‖")
axes[2].set_ylabel("modification (m/s)")
axes[3].step(run.t, run.extras["n_zone_active"], color=BLUE, label="active zone rows")
axes[3].set_ylabel("rows")
axes[3].set_xlabel("time (s)")
for ax in axes:
    ax.legend(fontsize=9, loc="upper right")
fig.tight_layout()


# %%
# Success rate against the number of dogs and sheep
# -------------------------------------------------
# A run succeeds when no sheep enters :math:`P` in 15 s. On this page each row uses 5
# seeded starts, to keep the page quick to build; the test suite
# (``tests/test_herding.py``) runs 100 seeded starts of one dog against one sheep, and
# ``make bench`` prints the whole table over 100 starts per row. Each row prints the
# command of its first run.

TEAMS = [(1, 1), (2, 2), (2, 5), (2, 10), (3, 5), (1, 3)]
SEEDS_ON_PAGE = 5
table = {team: success_rate(*team, SEEDS_ON_PAGE) for team in TEAMS}
print(f"{'dogs':>4s} {'sheep':>5s} {'success':>8s} {'infeasible runs':>15s}  command")
for (dogs, sheep), row in table.items():
    first = HerdingConfig(n_dogs=dogs, n_sheep=sheep)
    print(
        f"{dogs:4d} {sheep:5d} {row['success_rate']:8.0%} "
        f"{row['infeasible_runs']:9d}/{row['runs']}  "
        f"{run_command('herding', first)}"
    )

# %%
# Too many sheep for one dog
# --------------------------
# One dog against three sheep that start as one seeded cluster. At the default
# repulsion the dog's push at the zone's scale, :math:`k_r/R_P^2`, is below the pull at
# the zone's edge, so this filter (myopic, with a zero nominal input) must keep the dog
# close to each sheep; as the sheep fan out along the edge, the three zone rows ask for
# more than one velocity in the speed box can give. Infeasibility is a status, shown in
# purple: the dog stops (the defined fallback), and the sheep walk in (red). With
# ``--set repulsion=0.7`` the same filter holds these three sheep without an infeasible
# step: the :math:`k_r` sweep on :doc:`/theory/herding` measures where the change
# happens, and what a dog parked at the zone's centre would do.

lost = HerdingScenario(HerdingConfig(n_dogs=1, n_sheep=3))
lost_run = simulate(lost, steps=300)
lost_metrics = lost.metrics(lost_run)
first_infeasible = int(np.argmin(lost_run.qp_feasible))
first_breach = int(np.argmax(lost_run.extras["breaches"] > 0))
print(
    f"first infeasible step at t = {lost_run.t[first_infeasible]:.2f} s, "
    f"first breach at t = {lost_run.t[first_breach]:.2f} s; "
    f"{lost_metrics['infeasible_steps']} infeasible steps, "
    f"{lost_metrics['breaches']} sheep-steps inside P"
)
lost_anim = animate(
    lost_run,
    max_frames=60,
    title="One dog, three sheep: infeasible",
    overlay=herd_overlay(lost_run, 1, reach),
)

fig, axes = plt.subplots(2, 1, figsize=(7.5, 4.8), sharex=True, facecolor="white")
lost_distance = lost_run.extras["zone_distance"]
for i in range(lost_distance.shape[1]):
    axes[0].plot(
        lost_run.t, lost_distance[:, i], color=COMPARISON_COLORS[i], label=f"sheep {i}"
    )
axes[0].axhline(0.0, color=BLACK, linestyle="--", linewidth=1.0, label="edge of P")
axes[0].set_ylabel("distance to P (m)")
dog_status = lost_run.agent_status[:, 0]
for status in SafetyStatus:
    shown = np.where(dog_status == status, 1.0, np.nan)
    axes[1].plot(lost_run.t, shown, color=status.color, linewidth=8, label=status.label)
axes[1].set_yticks([])
axes[1].set_ylabel("dog's status")
axes[1].set_xlabel("time (s)")
for ax in axes:
    ax.legend(fontsize=9, loc="upper right", ncols=2)
fig.tight_layout()

# %%
# Herding to targets
# ------------------
# The second preset drives five sheep to five target points (a line 4 m to the right).
# Each sheep is pulled back towards its start (its home) at up to 0.4 m/s; the dogs'
# nominal input is an implicit-control law: it asks the sheep's velocity
# :math:`f(X, D)` to track :math:`k_t(T_i - x_i)` and differentiates that wish into dog
# velocities, through a damped least-squares inverse of :math:`\partial f/\partial D`.
# The QP keeps the dog-sheep and dog-dog distances and the speed box. At the targets
# the dogs hold each sheep against its pull home.

drive = HerdingScenario(HerdingConfig(preset="drive", n_dogs=5, n_sheep=5))
drive_run = simulate(drive, steps=400)
drive_metrics = drive.metrics(drive_run)
drive_reach = drive.reach()
drive_anim = animate(
    drive_run,
    max_frames=60,
    title="Drive: 5 dogs, 5 sheep",
    overlay=herd_overlay(drive_run, 5, drive_reach),
)
error = drive_run.extras["target_error"]
below = drive_run.t[int(np.argmax(error < 0.05))]
print(
    f"largest target error: {error[0]:.2f} m at the start, below 0.05 m from "
    f"t = {below:.1f} s, {error[-1]:.4f} m at 20 s; closest dog-sheep distance "
    f"{drive_metrics['min_herder_distance']:.3f} m"
)
fig, ax = plt.subplots(figsize=(7.5, 3.2), facecolor="white")
ax.plot(drive_run.t, error, color=BLUE, label="largest distance to a target")
ax.axhline(0.05, color=BLACK, linestyle="--", linewidth=1.0, label="0.05 m")
ax.set_xlabel("time (s)")
ax.set_ylabel("error (m)")
ax.set_yscale("log")
ax.legend(fontsize=9)
fig.tight_layout()

# %%
# The window
# ----------
# ``cbfdocs play herding`` opens the same scenario in a desktop window:
#
#     cbfdocs play herding
#
# * **click** on empty space: move the zone there (the sheep's goal moves with it);
# * **drag** a dog or a sheep: put it somewhere else, even inside the zone;
# * **sliders**: the number of dogs, the repulsion strength :math:`k_r`, the speed box
#   :math:`u_{\max}`, the zone radius :math:`R_P` and the HOCBF gains
#   :math:`\alpha_1, \alpha_2`;
# * **preset**: protect the zone or drive the sheep to targets;
# * **Add sheep** puts one more sheep on the ring where the sheep start; **Reset**
#   restarts, **Pause** stops and resumes the clock;
# * the readouts: breaches now, the smallest distance of a sheep to :math:`P` and of a
#   dog to a sheep, the status (and, driving, the largest target error).
#
# The picture is that window, drawn by :class:`cbfdocs.interactive.PlayWindow` while
# this page was built, four seconds into the default run.

spec = get_demo("herding")
window = PlayWindow(spec, spec.make(spec.config_cls()))
window.advance(80)
fig = window.freeze()

# sphinx_gallery_start_ignore
# The prose above states these; the page fails to build if they stop being true.
assert metrics["breaches"] == 0 and metrics["infeasible_steps"] == 0
assert 0.0 < metrics["min_zone_distance"] < 0.06
assert metrics["min_herder_distance"] >= config.d_min
assert np.sum(run.extras["n_zone_active"]) > 0
assert table[(1, 1)]["success_rate"] == 1.0 and table[(1, 3)]["success_rate"] < 0.5
assert table[(1, 3)]["infeasible_runs"] > 0
assert lost_metrics["infeasible_steps"] > 0 and lost_metrics["breaches"] > 0
assert first_infeasible <= first_breach
assert error[-1] < 0.05 and np.all(error[drive_run.t >= below] < 0.05)
assert drive_metrics["min_herder_distance"] >= config.d_min
assert len(explorer.runs) == 16
# sphinx_gallery_end_ignore

plt.show()

# %%
# Rerun any of this from the shell, for example the failure case::
#
#     cbfdocs run herding --set n_dogs=1 --set n_sheep=3 --json
#
# .. details:: Differences from CBF Lab
#
#    CBF Lab names a "Multi-Robot Herding Simulation" without describing it, so this
#    page is designed here: the evader model, the protected-zone barrier of relative
#    degree 2 with its high-order CBF rows, the dogs' distance rows and the one QP over
#    all dogs follow Grover et al. (CDC 2022); the drive preset follows the
#    implicit-control idea of Sebastian, Montijano and Sagüés (T-RO 2022) with a law of
#    its own (see the theory page). The sheep's goal pull is smoothly saturated, a
#    choice of this page.

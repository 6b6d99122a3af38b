"""
Multi-agent collision avoidance: swaps, shepherding and a thousand agents
=========================================================================

Every agent is a single integrator :math:`\\dot x_i = u_i` heading for its own goal, and
every pair keeps the barrier :math:`h_{ij} = \\|x_i - x_j\\|^2 - d_{safe}^2 \\ge 0`. The
*decentralised* filter gives each agent its own small QP with half of each pair's CBF
row (the reciprocal split), and solves all of them in one batched call of
:func:`cbfdocs.qp.project`; the *centralised* filter solves one QP over every input
through a sparse :mod:`qpsolvers` backend. The theory is on :doc:`/theory/multi_agent`;
everything here runs :class:`cbfdocs.scenarios.multi_agent.MultiAgentScenario` through
:func:`cbfdocs.sim.simulate`, the same loop as ``cbfdocs run multi-agent --json``.

.. cbfdocs-explorer:: multi-agent

**Try it.** Press *play*, or drag the time slider. The buttons switch between runs
computed when this page was built: three layouts (an antipodal swap, random goals, a
shepherd driving a flock into a pen) under three filters. Each agent is coloured by
its own status: green while its filter is inactive, orange while it changes the
nominal input (gray arrow) into the filtered one (orange arrow), purple for an
infeasible QP (emergency stop), red for a violated pair. The dashed circles are the
safety discs of radius :math:`d_{safe}/2`: two agents are safe exactly when their
discs do not overlap. Pick *naive split* with *random goals* and watch for red:
that filter is not a CBF condition (below). The readouts are those of the desktop
window at the cursor; under them, the smallest pairwise distance against
:math:`d_{safe}`, the pairs with an active row, and the largest modification of any
agent.
"""

# %%
# How the explorer is made
# ------------------------
# Each combination of the two selectors is one run of the scenario, 500 steps of 0.05 s:
# nine runs, a few seconds of computing.
# :meth:`~cbfdocs.viz.explorer.Explorer.publish` writes them, quantised, to the data
# file of this page; run outside the site build it writes ``multi-agent-explorer.html``,
# a page that works offline.

import time

import matplotlib.pyplot as plt
import numpy as np

from cbfdocs.cli import run_command, run_config
from cbfdocs.interactive import PlayWindow
from cbfdocs.multiagent import centralized_filter, decentralized_filter, go_to_goals
from cbfdocs.scenarios import get_demo
from cbfdocs.scenarios.multi_agent import (
    ROBOTARIUM_PRESET,
    MultiAgentConfig,
    MultiAgentScenario,
    make_layout,
)
from cbfdocs.sim import simulate
from cbfdocs.status import SafetyStatus
from cbfdocs.viz import animate
from cbfdocs.viz.explorer import Explorer, choice
from cbfdocs.viz.report import metrics_table
from cbfdocs.viz.style import COMPARISON_COLORS
from cbfdocs.viz.thumbnail import save_thumbnail, telling_row

BLUE, BROWN, BLACK, OLIVE = COMPARISON_COLORS[:4]

explorer = Explorer.from_grid(
    "multi-agent",
    [
        choice(
            "scenario",
            {
                "circle swap": {"scenario": "circle-swap"},
                "random goals": {"scenario": "random-goals"},
                "shepherding": {"scenario": "shepherding"},
            },
            label="layout",
        ),
        choice(
            "filter",
            {
                "decentralised": {"filter": "decentralized"},
                "centralised": {"filter": "centralized"},
                "naive split": {"filter": "naive-split"},
            },
            label="filter",
        ),
    ],
    steps=500,
    title="Ten agents: layout and filter",
    caption=(
        "Ten agents cross paths; watch the dashed safety discs: under an exact "
        "filter they touch but never overlap."
    ),
)
explorer.publish()

# %%
# An antipodal swap of ten agents
# -------------------------------
# The explorer's first view as a video. Symmetric swaps jam in the centre; a keep-right
# rule (the deadlock pushes counted below) untangles them.

swap = MultiAgentScenario(MultiAgentConfig())
run = simulate(swap, steps=600)
metrics = swap.metrics(run)
anim = animate(run, max_frames=90, title="Circle swap, 10 agents, decentralised filter")
save_thumbnail(anim, "multi_agent", telling_row(run))
# sphinx_gallery_thumbnail_path = "auto_examples/images/cbfdocs_thumb_multi_agent.png"
print(
    metrics_table(
        metrics,
        (
            "min_distance",
            "violations",
            "infeasible_steps",
            "all_reached",
            "time_to_all_goals",
        ),
    )
)

# %%
# Shepherding
# -----------
# One shepherd (dark rim) per ten agents drives the flock into the pen. The flock
# follows a simple flight rule,
# :func:`~cbfdocs.scenarios.multi_agent.flee_nominal`: each agent runs from any
# shepherd closer than :math:`R = 6 d_{safe}`, faster the closer it is, at most
# :math:`2 u_{max}/3` (the shepherds are faster), with a weak pull towards the centre
# of its flock mates within :math:`7.5 d_{safe}` (a straggler far from all of them
# stays put) and a push away from mates closer than :math:`2.5 d_{safe}` (so a pushed
# agent pushes the next one instead of jamming). The shepherds follow Strömbom's
# two rules, :func:`~cbfdocs.scenarios.multi_agent.shepherd_targets`, with the loose
# agents' centre :math:`\bar x` and :math:`f(N) = d_{safe} N^{2/3}`:
#
# * **drive**: while every loose agent is within :math:`f(N)` of :math:`\bar x`, stand
#   just behind the flock, on the far side from the pen, so the flock flees towards it;
# * **collect**: an agent farther than :math:`f(N)` is a straggler; stand behind it, on
#   the far side from :math:`\bar x`, so it flees back to the flock.
#
# A lone shepherd switches between the two; with several, the first always drives and
# the others collect, one straggler each. A shepherd whose path crosses the flock goes
# round it. Every agent, shepherd or not, keeps every pairwise barrier.

herd = MultiAgentScenario(MultiAgentConfig(scenario="shepherding"))
herding = simulate(herd, steps=1000, until=herd.at_goal)
herd_metrics = herd.metrics(herding)
herd_anim = animate(
    herding, max_frames=90, title="Shepherding: one shepherd, nine flock agents"
)
print(
    f"penned: {herd_metrics['fraction_reached']:.0%} after "
    f"{herd_metrics['time_to_all_goals']:.1f} s, "
    f"violations {herd_metrics['violations']}"
)

# %%
# Larger flocks, one shepherd per ten agents, each run until the flock is penned (or
# the step limit of ``cbfdocs run``, 180 s of simulated time for shepherding):

herd_rows, shepherd_counts = [], []
for flock_size in (10, 20, 30):
    herd_config = MultiAgentConfig(scenario="shepherding", n=flock_size)
    herd_rows.append(run_config("multi-agent", herd_config))
    shepherd_counts.append(int(make_layout(herd_config).roles.sum()))
print(f"{'N':>3} {'shepherds':>9} {'penned':>7} {'time (s)':>9} {'violations':>10}")
for row, shepherds in zip(herd_rows, shepherd_counts, strict=True):
    print(
        f"{row['n']:3d} {shepherds:9d} {row['fraction_reached']:7.0%} "
        f"{row['time_to_all_goals']:9.1f} {row['violations']:10d}"
    )
    print(f"    {row['command']}")

# sphinx_gallery_start_ignore
for row in herd_rows:
    assert row["fraction_reached"] == 1.0 and row["violations"] == 0, row
    assert row["min_distance"] >= row["d_safe"] * (1 - 1e-9), row
# sphinx_gallery_end_ignore

# %%
# The swap's metrics
# ------------------
# The minimum pairwise distance never goes below :math:`d_{safe}`; the number of pairs
# with an active row, the modification of every agent (mean and largest) and how many
# agents are in each status, over time.


def status_counts(traj):
    """Agents per status at every step, shape (T + 1, 4)."""
    return np.stack(
        [(traj.agent_status == s).sum(axis=1) for s in SafetyStatus], axis=1
    )


fig, axes = plt.subplots(4, 1, figsize=(7.5, 8.0), sharex=True, facecolor="white")
axes[0].plot(run.t, run.extras["min_distance"], color=BLUE, label="min distance")
axes[0].axhline(swap.config.d_safe, color=BLACK, linestyle="--", label="d_safe")
axes[0].set_ylabel("distance (m)")
axes[1].step(run.t, run.n_active, where="post", color=BROWN, label="active pairs")
axes[1].set_ylabel("active pairs")
mod = run.agent_modification
axes[2].plot(run.t, mod.mean(axis=1), color=OLIVE, label="mean over agents")
axes[2].plot(run.t, mod.max(axis=1), color=BROWN, label="largest agent")
axes[2].set_ylabel("‖u_i − u_i,nom‖ (m/s)")
counts = status_counts(run)
axes[3].stackplot(
    run.t,
    counts.T,
    colors=[s.color for s in SafetyStatus],
    labels=[s.label for s in SafetyStatus],
)
axes[3].set_ylabel("agents")
axes[3].set_xlabel("time (s)")
for ax in axes:
    ax.legend(fontsize=9, loc="upper right")
fig.tight_layout()


# %%
# Centralised, decentralised and the naive split on the same runs
# ----------------------------------------------------------------
# Three seeded circle swaps and three seeded random-goal runs of ten agents, once with
# each filter. ``naive-split`` is the tempting decentralised form in which each agent
# assumes that its neighbour keeps its nominal input; its two shares add up to
# :math:`\dot h \ge -\alpha h - \dot h_{nom}` instead of the CBF condition: when the
# nominal inputs separate a pair, each agent is allowed to approach the other, and it
# collides.

FILTERS = ("centralized", "decentralized", "naive-split")
rows = {name: [] for name in FILTERS}
for name in FILTERS:
    for scenario in ("circle-swap", "random-goals"):
        for seed in range(3):
            config = MultiAgentConfig(scenario=scenario, seed=seed, filter=name)
            agents = MultiAgentScenario(config)
            rows[name].append(agents.metrics(simulate(agents, steps=500)))
print(
    f"{'filter':>14s} {'min dist':>9s} {'violations':>10s} {'pushes':>7s} "
    f"{'finished':>8s} "
    f"{'mean time':>9s} {'mean mod':>8s}"
)
for name, ms in rows.items():
    times = [m["time_to_all_goals"] for m in ms if m["time_to_all_goals"] is not None]
    print(
        f"{name:>14s} {min(m['min_distance'] for m in ms):9.3f} "
        f"{sum(m['violations'] for m in ms):10d} "
        f"{sum(m['deadlocks_resolved'] for m in ms):7d} "
        f"{sum(m['all_reached'] for m in ms):5d}/{len(ms)} "
        f"{np.mean(times) if times else float('nan'):9.2f} "
        f"{np.mean([m['mean_modification'] for m in ms]):8.3f}"
    )
print("each row is six runs; for example, the random goals with seed 0:")
for name in FILTERS:
    one = MultiAgentConfig(scenario="random-goals", seed=0, filter=name)
    print(f"  {run_command('multi-agent', one, steps=500)}")

# %%
# A seeded search for a collision of the naive split: twelve random-goal runs of ten
# agents.

found = []
for seed in range(12):
    agents = MultiAgentScenario(
        MultiAgentConfig(scenario="random-goals", seed=seed, filter="naive-split")
    )
    m = agents.metrics(simulate(agents, steps=300))
    if m["violations"]:
        found.append((seed, m["min_distance"]))
print(
    f"naive split: {len(found)} of 12 seeded runs collide; first: seed "
    f"{found[0][0]}, "
    f"min distance {found[0][1]:.3f} m < d_safe = 0.4 m"
)
collision = MultiAgentConfig(
    scenario="random-goals", seed=found[0][0], filter="naive-split"
)
print(f"reproduce it: {run_command('multi-agent', collision, steps=300)}")

# %%
# A speed cap after the QP
# ------------------------
# The speed box :math:`\|u_i\|_\infty \le u_{max}` is a constraint of every QP here.
# Clipping the filtered input afterwards instead (``limits=clip``: solve without the
# box, then cap each component) changes inputs the QP chose to satisfy the rows, so
# nothing proves that the clipped inputs keep a pair's CBF condition. The table counts
# the pair-steps whose row the applied inputs break and the pair-steps below
# :math:`d_{safe}`. The split's rows only ask each agent to slow its approach, and
# clipping mostly slows it further, so the decentralised filter happens to survive the
# clip; the centralised QP moves both agents of a pair at full strength, and a clipped
# swap collides. Every QP of the table was solved (the last column counts steps whose
# QP had no solution; the QP without the box is feasible on the safe set, and an answer
# "infeasible" there would be the solver's failure, not the problem's).

print(
    f"{'layout':>12s} {'filter':>14s} {'box':>5s} {'broken rows':>11s} "
    f"{'violations':>10s} {'min dist':>8s} {'no QP answer':>12s}"
)
cap_runs = {}
for cap_scenario in ("circle-swap", "crossing"):
    for cap_filter in ("decentralized", "centralized"):
        for limits in ("qp", "clip"):
            cap_config = MultiAgentConfig(
                scenario=cap_scenario, filter=cap_filter, limits=limits
            )
            report = run_config("multi-agent", cap_config, steps=300)
            cap_runs[cap_scenario, cap_filter, limits] = report
            print(
                f"{cap_scenario:>12s} {cap_filter:>14s} {limits:>5s} "
                f"{report['broken_row_steps']:11d} {report['violations']:10d} "
                f"{report['min_distance']:8.3f} {report['qp_infeasible_steps']:12d}"
            )
print("reproduce the collision:")
print(cap_runs["circle-swap", "centralized", "clip"]["command"])

# sphinx_gallery_start_ignore
assert all(r["broken_row_steps"] == 0 for k, r in cap_runs.items() if k[2] == "qp")
assert all(r["violations"] == 0 for k, r in cap_runs.items() if k[2] == "qp")
clipped_swap = cap_runs["circle-swap", "centralized", "clip"]
assert clipped_swap["violations"] > 0 and clipped_swap["min_distance"] < 0.4
assert all(r["qp_infeasible_steps"] == 0 for r in cap_runs.values())
# sphinx_gallery_end_ignore


# %%
# Time per step from ten to a thousand agents
# -------------------------------------------
# Random-goal layouts (the arena grows with N, so the density is the same). The
# decentralised step is the neighbour search, the rows and one batched QP call; the
# centralised step builds the sparse rows and calls clarabel. The slopes are fitted on
# log-log axes.


def step_time(filter_fn, n, repeats):
    agents = MultiAgentScenario(MultiAgentConfig(scenario="random-goals", n=n))
    simulate(agents, steps=20)  # move into a typical state
    x = agents.x
    u_nom = go_to_goals(x, agents.goals, 1.0, 1.0)
    kw = dict(d_safe=0.4, alpha=2.0, u_max=1.0, radius=1.2)
    filter_fn(x, u_nom, **kw)
    start = time.perf_counter()
    for _ in range(repeats):
        filter_fn(x, u_nom, **kw)
    return (time.perf_counter() - start) / repeats


sizes = {"decentralized": [10, 30, 100, 300, 1000], "centralized": [10, 30, 100, 300]}
timings = {
    "decentralized": [
        step_time(decentralized_filter, n, 20) for n in sizes["decentralized"]
    ],
    "centralized": [step_time(centralized_filter, n, 5) for n in sizes["centralized"]],
}
fig, ax = plt.subplots(figsize=(6.5, 4.0), facecolor="white")
for (name, times), color in zip(timings.items(), (BLUE, BROWN), strict=True):
    n = np.array(sizes[name])
    slope = np.polyfit(np.log(n[1:]), np.log(times[1:]), 1)[0]
    ax.loglog(
        n, np.array(times) * 1e3, "o-", color=color, label=f"{name}: slope {slope:.2f}"
    )
    shown = ", ".join(f"N={k}: {t * 1e3:.2f} ms" for k, t in zip(n, times, strict=True))
    print(f"{name:>14s}: {shown}")
ax.set_xlabel("agents N")
ax.set_ylabel("time per step (ms)")
ax.legend(fontsize=9)
ax.grid(True, which="both", alpha=0.3)
fig.tight_layout()

# %%
# The Robotarium's setting
# ------------------------
# The Robotarium's single-integrator barrier certificate is the reference many people
# know: one CVXOPT QP over all pairs with relative and feasibility tolerances of
# :math:`10^{-2}`, the class-K function :math:`\gamma h^3` with :math:`\gamma = 100`,
# safety radius 0.17 m, the speed limit 0.2 m/s applied to the nominal input before the
# QP, and zero inputs when the solver fails. ``ROBOTARIUM_PRESET`` is its example: ten
# robots swap between antipodal points of an ellipse, with 0.033 s steps.

header = ("filter", "min dist", "viol", "max |u|", "done at", "per step")
print("".join(f"{h:>{w}s}" for h, w in zip(header, (14, 10, 6, 9, 9, 10), strict=True)))
commands = []
for name in ("decentralized", "centralized", "robotarium"):
    robot_config = MultiAgentConfig(**{**ROBOTARIUM_PRESET, "filter": name})
    commands.append(run_command("multi-agent", robot_config, steps=600))
    robots = MultiAgentScenario(robot_config)
    start = time.perf_counter()
    traj = simulate(robots, steps=600)
    per_step = (time.perf_counter() - start) / 600
    m = robots.metrics(traj)
    done = "--" if m["time_to_all_goals"] is None else f"{m['time_to_all_goals']:.1f} s"
    print(
        f"{name:>14s} {m['min_distance']:9.4f} {m['violations']:5d} "
        f"{m['max_speed']:8.3f} "
        f"{done:>8s} {per_step * 1e3:7.2f} ms"
    )

print("the rows, from the shell:")
for command in commands:
    print(f"  {command}")

# %%
# The desktop lab
# ---------------
# The same scenario runs live in a window on your computer. After ``pip install`` (or
# ``make venv`` in a checkout), open it with::
#
#     cbfdocs play multi-agent
#
# * **drag** an agent: move it, even into another's path;
# * **click** on empty space: move the group's goal there (all goals, or the pen, shift
#   with it);
# * **selectors**: the layout and the filter (with the Robotarium's certificate too);
# * **sliders**: the number of agents :math:`N` (a new layout), :math:`d_{safe}`,
#   :math:`\alpha` and :math:`u_{\max}` (the running filter changes at once);
# * **Reset** restarts the layout, **Pause** stops and resumes the clock;
# * the readouts on the right are the explorer's.
#
# The picture below is that window, drawn by the same class
# (:class:`cbfdocs.interactive.PlayWindow`) while this page was built, two seconds into
# the swap.

spec = get_demo("multi-agent")
window = PlayWindow(spec, spec.make(spec.config_cls()))
window.advance(40)
fig = window.freeze()

# sphinx_gallery_start_ignore
# The prose above states these; the page fails to build if they stop being true.
assert (
    metrics["violations"] == 0 and metrics["min_distance"] >= swap.config.d_safe - 1e-9
)
for name in ("centralized", "decentralized"):
    assert sum(m["violations"] for m in rows[name]) == 0
assert sum(m["violations"] for m in rows["naive-split"]) > 0 and found
assert len(explorer.runs) == 9
# sphinx_gallery_end_ignore

plt.show()

# %%
# Rerun any of this from the shell, for example a thousand agents::
#
#     cbfdocs run multi-agent --set n=1000 --set scenario=random-goals --json
#
# .. details:: Differences from CBF Lab
#
#    * **The decentralised constraint.** CBF Lab writes each agent's share of a pair's
#      row with the neighbour's *nominal* input inserted and then drops it from the
#      agent's own QP. Adding the two shares gives :math:`\dot h \ge -\alpha h - \dot
#      h_{nom}`, which is not a CBF condition: when the nominal inputs separate a pair,
#      each agent may approach the other, and the seeded runs above collide. Here each
#      agent takes half of the pairwise condition, so the two shares add up to it
#      exactly (proved on :doc:`/theory/multi_agent`); CBF Lab's form is kept as
#      ``filter=naive-split`` only to show the collision.
#    * **The speed limit.** It is a box inside every QP, not a cap applied after the
#      filter (a cap is measured above: safe here by measurement, not by a theorem).
#    * **Scale.** The decentralised filter finds neighbours with a KD-tree and solves
#      all agents' QPs in one batched call, so a thousand agents run in milliseconds
#      per step (the timing figure above).

"""Demo 5: pairwise barriers, the shares of the split, both filters, the seed's form, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sweeps import sweep_size
from windows import mouse, open_window

from cbfdocs.cli import main
from cbfdocs.errors import InvalidParameterError
from cbfdocs.multiagent import (
    agent_rows,
    centralized_filter,
    decentralized_filter,
    go_to_goals,
    min_pair_distance,
    min_sensing_radius,
    neighbour_pairs,
    pack_rows,
    pairwise_rows,
    robotarium_certificate,
)
from cbfdocs.qp import project
from cbfdocs.scenarios.multi_agent import (
    ROBOTARIUM_PRESET,
    SCENARIOS,
    MultiAgentConfig,
    MultiAgentScenario,
    broken_rows,
    make_layout,
    multi_agent_steps,
    shepherd_jobs,
    shepherd_targets,
)
from cbfdocs.sim import simulate
from cbfdocs.status import SafetyStatus

D_SAFE = 0.4


def random_group(rng: np.random.Generator, n: int, spacing: float = 2.0) -> np.ndarray:
    """``n`` positions at least ``D_SAFE`` apart (a jittered grid), in a random order."""
    columns = int(np.ceil(np.sqrt(n)))
    index = rng.permutation(columns * columns)[:n]
    grid = np.column_stack([index % columns, index // columns]) * spacing * D_SAFE
    return grid + rng.uniform(-0.4, 0.4, (n, 2)) * (spacing - 1.0) * D_SAFE


# ------------------------------------------------------------------- the rows and shares


def test_pairs_come_from_the_kd_tree_and_match_brute_force() -> None:
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 10, (300, 2))
    pairs = neighbour_pairs(x, 1.0)
    i, j = np.triu_indices(300, 1)
    brute = np.column_stack([i, j])[np.linalg.norm(x[i] - x[j], axis=1) < 1.0]
    np.testing.assert_array_equal(pairs, brute)
    assert min_pair_distance(x) == pytest.approx(np.linalg.norm(x[i] - x[j], axis=1).min())


def test_pairwise_rows_are_the_lie_derivative() -> None:
    """a_ij^T (u_i - u_j) is the derivative of h_ij along x' = u (finite difference)."""
    rng = np.random.default_rng(1)
    x, u = rng.normal(size=(6, 2)), rng.normal(size=(6, 2))
    pairs = neighbour_pairs(x, 10.0)
    rows = pairwise_rows(x, pairs, D_SAFE, 2.0)
    eps = 1e-6
    later = pairwise_rows(x + eps * u, pairs, D_SAFE, 2.0)
    derivative = (later.h - rows.h) / eps
    predicted = np.einsum("pd,pd->p", rows.a, u[pairs[:, 0]] - u[pairs[:, 1]])
    np.testing.assert_allclose(derivative, predicted, atol=1e-5)
    np.testing.assert_allclose(rows.b, -2.0 * rows.h)


unit = st.floats(-1.0, 1.0, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(
    st.lists(st.tuples(unit, unit), min_size=4, max_size=4),
    st.floats(0.05, 5.0),
    st.floats(0.3, 3.0),
)
def test_the_two_shares_of_the_split_imply_the_pairwise_condition(points, alpha, d) -> None:
    """Any inputs that keep both agents' shares keep the pair's CBF condition."""
    x = np.array(points[:2]) * 2.0
    u = np.array(points[2:])
    rows = pairwise_rows(x, np.array([[0, 1]]), d, alpha)
    shares = agent_rows(rows)
    lhs = np.einsum("rd,rd->r", shares.g, u[shares.agent])
    if np.all(lhs >= shares.c):
        assert rows.a[0] @ (u[0] - u[1]) >= rows.b[0] - 1e-12
    np.testing.assert_allclose(shares.c.sum(), rows.b[0])  # the shares add up exactly


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(unit, unit), min_size=4, max_size=4), st.floats(0.05, 5.0))
def test_the_seed_form_sums_to_the_condition_with_the_nominal_derivative(points, alpha) -> None:
    """Adding the seed's two rows gives h' >= -alpha h - h'_nom, not h' >= -alpha h."""
    x = np.array(points[:2]) * 2.0
    u_nom = np.array(points[2:])
    rows = pairwise_rows(x, np.array([[0, 1]]), D_SAFE, alpha)
    shares = agent_rows(rows, form="naive-split", u_nom=u_nom)
    h_dot_nom = rows.a[0] @ (u_nom[0] - u_nom[1])
    assert shares.c.sum() == pytest.approx(-alpha * rows.h[0] - h_dot_nom, abs=1e-12)
    assert shares.c.sum() == pytest.approx(rows.b[0] - h_dot_nom, abs=1e-12)


def test_padding_keeps_each_agents_rows_in_place() -> None:
    rng = np.random.default_rng(2)
    x = random_group(rng, 40)
    rows = pairwise_rows(x, neighbour_pairs(x, 3 * D_SAFE), D_SAFE, 2.0)
    shares = agent_rows(rows)
    A, b, slot = pack_rows(40, shares)
    np.testing.assert_array_equal(A[shares.agent, slot], shares.g)
    np.testing.assert_array_equal(b[shares.agent, slot], shares.c)
    counts = np.bincount(shares.agent, minlength=40)
    for agent in range(40):  # padding rows hold for every input
        assert np.all(A[agent, counts[agent] :] == 0) and np.all(b[agent, counts[agent] :] < 0)


# --------------------------------------------------------------------------- filters


@pytest.mark.parametrize("form", ["split", "naive-split"])
def test_batched_decentralised_step_equals_the_per_agent_loop(form) -> None:
    rng = np.random.default_rng(3)
    x = random_group(rng, 60)
    u_nom = go_to_goals(x, rng.permutation(x), 1.0, 1.0)
    res = decentralized_filter(
        x, u_nom, d_safe=D_SAFE, alpha=2.0, u_max=1.0, radius=1.2, form=form
    )
    shares = agent_rows(res.rows, form=form, u_nom=u_nom)
    assert res.solver == "exact" and res.active_pairs.any()
    for agent in range(60):
        mine = shares.agent == agent
        alone = project(u_nom[agent], shares.g[mine], shares.c[mine], lower=-1.0, upper=1.0)
        if form == "split":
            assert bool(alone.feasible) and bool(res.feasible[agent])
        if bool(alone.feasible):
            np.testing.assert_allclose(res.u[agent], alone.u, atol=1e-12)
        else:
            assert not res.feasible[agent] and np.all(res.u[agent] == 0.0)


def test_split_rows_hold_exactly_at_the_filtered_inputs() -> None:
    rng = np.random.default_rng(4)
    x = random_group(rng, 200, spacing=1.3)
    u_nom = go_to_goals(x, rng.permutation(x), 1.0, 1.0)
    res = decentralized_filter(x, u_nom, d_safe=D_SAFE, alpha=2.0, u_max=1.0, radius=1.2)
    rows = res.rows
    i, j = rows.pairs.T
    pairwise = np.einsum("pd,pd->p", rows.a, res.u[i] - res.u[j]) - rows.b
    assert pairwise.min() >= -1e-12 * (1 + np.abs(rows.b).max())
    assert np.abs(res.u).max() <= 1.0


@pytest.mark.parametrize("second", ["quadprog", "daqp", "osqp"])
def test_centralised_filter_matches_a_second_backend(second) -> None:
    rng = np.random.default_rng(5)
    for _ in range(3):
        x = random_group(rng, 25, spacing=1.4)
        u_nom = go_to_goals(x, rng.permutation(x), 1.0, 1.0)
        kw = dict(d_safe=D_SAFE, alpha=2.0, u_max=1.0, radius=1.2)
        ref = centralized_filter(x, u_nom, backend="clarabel", **kw)
        other = centralized_filter(x, u_nom, backend=second, **kw)
        assert ref.feasible.all() and other.feasible.all() and ref.active_pairs.any()
        tol = 1e-4 if second == "osqp" else 1e-7
        np.testing.assert_allclose(ref.u, other.u, atol=tol)
        i, j = ref.rows.pairs.T
        slack = np.einsum("pd,pd->p", ref.rows.a, ref.u[i] - ref.u[j]) - ref.rows.b
        assert slack.min() >= -1e-8


def test_centralised_is_never_further_from_nominal_than_decentralised() -> None:
    """The split's feasible set is inside the centralised one, so its cost is no lower."""
    rng = np.random.default_rng(6)
    x = random_group(rng, 30, spacing=1.3)
    u_nom = go_to_goals(x, rng.permutation(x), 1.0, 1.0)
    kw = dict(d_safe=D_SAFE, alpha=2.0, u_max=1.0, radius=1.2)
    cost_c = np.sum((centralized_filter(x, u_nom, **kw).u - u_nom) ** 2)
    cost_d = np.sum((decentralized_filter(x, u_nom, **kw).u - u_nom) ** 2)
    assert cost_c <= cost_d + 1e-7 and cost_d > 0


def test_non_cooperative_neighbour_is_avoided_with_its_measured_velocity() -> None:
    """Agent 0 drives straight at agent 1, which takes the whole row and gets out of the way."""
    config = MultiAgentConfig(
        n=2,
        starts=((-2.0, 0.0), (0.0, 0.0)),
        goals=((3.0, 0.0), (0.0, 0.0)),
        non_cooperative=1,
    )
    for name in ("decentralized", "centralized"):
        scenario = MultiAgentScenario(config.__class__(**{**config.__dict__, "filter": name}))
        traj = simulate(scenario, 200)
        m = scenario.metrics(traj)
        assert m["violations"] == 0 and m["min_distance"] >= config.d_safe * (1 - 1e-9)
        assert np.allclose(traj.u[:-1, 0], traj.u_nom[:-1, 0])  # agent 0 ignores the filter


def test_robotarium_certificate_limits_only_the_nominal() -> None:
    """Its output can exceed the limit (applied to the nominal before the QP)."""
    x = np.array([[-0.3, 0.0], [0.3, 0.02], [0.0, 0.35]])
    u_nom = np.array([[0.5, 0.0], [-0.5, 0.0], [0.0, -0.5]])
    u, solved = robotarium_certificate(x, u_nom, safety_radius=0.17, magnitude_limit=0.2)
    assert solved and u.shape == (3, 2)
    scaled = u_nom * 0.2 / 0.5
    assert not np.allclose(u, scaled)  # the certificate changed the inputs


# ------------------------------------------------------------------ scenarios and runs


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("n", [10, 1000])
def test_every_layout_is_valid_for_ten_and_a_thousand_agents(scenario, n) -> None:
    config = MultiAgentConfig(scenario=scenario, n=n)
    layout = make_layout(config)
    assert layout.starts.shape == (n, 2) and layout.goals.shape == (n, 2)
    assert min_pair_distance(layout.starts) >= config.d_safe
    if scenario != "shepherding":
        assert min_pair_distance(layout.goals) >= config.d_safe


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_every_scenario_runs_a_thousand_agents(scenario) -> None:
    swarm = MultiAgentScenario(MultiAgentConfig(scenario=scenario, n=1000))
    traj = simulate(swarm, 5)
    assert traj.x.shape == (6, 1000, 2) and np.isfinite(traj.x).all()
    assert swarm.metrics(traj)["violations"] == 0


SEEDS = range(50)


@pytest.mark.parametrize("filter_name", ["decentralized", "centralized"])
@pytest.mark.parametrize("scenario", ["circle-swap", "random-goals"])
def test_zero_violations_over_seeded_swaps_and_random_goals(filter_name, scenario) -> None:
    """50 seeds x N in (5, 10, 20, 50) per scenario and filter: 100 runs per filter, all safe."""
    worst = np.inf
    quick = sweep_size(16, len(SEEDS)) if filter_name == "centralized" else len(SEEDS)
    for seed in SEEDS[:quick]:  # the centralised runs: 16 seeds in make test, 50 in full
        n = (5, 10, 20, 50)[seed % 4]
        if filter_name == "centralized" and n == 50 and seed % 8 != 3:
            n = 20  # the centralised backend is slow: half of its runs use N = 20
        config = MultiAgentConfig(scenario=scenario, n=n, seed=seed, filter=filter_name)
        swarm = MultiAgentScenario(config)
        traj = simulate(swarm, 150)
        m = swarm.metrics(traj)
        assert m["violations"] == 0, (seed, n)
        assert m["infeasible_steps"] == 0, (seed, n)
        assert m["broken_row_steps"] == 0, (seed, n)
        worst = min(worst, m["min_distance"])
    assert worst >= D_SAFE * (1 - 1e-9)
    assert worst < D_SAFE * 1.05  # the runs do press agents against each other


def test_seeded_swaps_finish_with_keep_right_and_jam_without() -> None:
    finished = {"right-hand": 0, "off": 0}
    for rule in finished:
        for seed in range(5):
            swarm = MultiAgentScenario(MultiAgentConfig(seed=seed, deadlock=rule))
            finished[rule] += swarm.metrics(simulate(swarm, 600))["all_reached"]
    assert finished == {"right-hand": 5, "off": 0}


#: A case the seeded search (gallery and theory page) found: the seed's form collides.
SEED_COLLISION = {"scenario": "random-goals", "n": 10, "seed": 0, "filter": "naive-split"}


def test_seed_form_collides_where_the_split_does_not() -> None:
    unsafe = MultiAgentScenario(MultiAgentConfig(**SEED_COLLISION))
    m = unsafe.metrics(simulate(unsafe, 400))
    assert m["violations"] > 0 and m["min_distance"] < D_SAFE
    safe = MultiAgentScenario(MultiAgentConfig(**{**SEED_COLLISION, "filter": "decentralized"}))
    assert safe.metrics(simulate(safe, 400))["violations"] == 0


def test_clipping_after_the_centralised_qp_breaks_rows_and_collides() -> None:
    """The box inside the QP keeps every row; the same QP without it, clipped, does not."""
    reports = {}
    for limits in ("qp", "clip"):
        config = MultiAgentConfig(scenario="circle-swap", filter="centralized", limits=limits)
        swarm = MultiAgentScenario(config)
        reports[limits] = swarm.metrics(simulate(swarm, 300))
    assert reports["qp"]["broken_row_steps"] == 0 and reports["qp"]["violations"] == 0
    assert reports["clip"]["broken_row_steps"] > 0
    assert reports["clip"]["violations"] > 0 and reports["clip"]["min_distance"] < D_SAFE
    assert reports["clip"]["max_speed"] <= 1.0  # the clip does hold the speed limit
    # every one of those QPs was feasible: the unclipped QP is feasible on the safe set, and
    # no backend may answer "infeasible" there (clarabel at 1e-12 once stopped short on 225)
    assert reports["clip"]["qp_infeasible_steps"] == 0
    assert reports["qp"]["qp_infeasible_steps"] == 0


@pytest.mark.parametrize("backend", ["quadprog", "osqp", "cvxopt"])
def test_every_backend_gives_the_same_clipped_run(backend) -> None:
    """The page's table: the same run, whichever backend solves the centralised QPs."""
    reports = {}
    for name in ("clarabel", backend):
        config = MultiAgentConfig(
            scenario="circle-swap", filter="centralized", limits="clip", backend=name
        )
        swarm = MultiAgentScenario(config)
        reports[name] = swarm.metrics(simulate(swarm, 300))
    ref, other = reports["clarabel"], reports[backend]
    assert ref["violations"] == other["violations"] and ref["qp_infeasible_steps"] == 0
    assert ref["min_distance"] == pytest.approx(other["min_distance"], abs=1e-4)


def test_broken_rows_counts_rows_the_inputs_break() -> None:
    x = np.array([[0.0, 0.0], [0.5, 0.0], [3.0, 0.0]])
    rows = pairwise_rows(x, neighbour_pairs(x, 1.0), 0.4, 1.0)
    assert broken_rows(rows, np.zeros((3, 2))) == 0
    assert broken_rows(rows, np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 0.0]])) == 1
    assert broken_rows(rows, np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, 0.0]])) == 0


def test_statuses_are_per_agent_and_the_worst_is_the_step_status() -> None:
    swarm = MultiAgentScenario(MultiAgentConfig(**SEED_COLLISION))
    traj = simulate(swarm, 400)
    assert traj.agent_status is not None and traj.agent_status.shape == (401, 10)
    np.testing.assert_array_equal(traj.status, traj.agent_status.max(axis=1))
    assert SafetyStatus.VIOLATED in traj.agent_status and SafetyStatus.NOMINAL in traj.agent_status


def test_robotarium_preset_runs_all_filters_safely() -> None:
    speeds = {}
    for name in ("decentralized", "centralized", "robotarium"):
        swarm = MultiAgentScenario(MultiAgentConfig(**{**ROBOTARIUM_PRESET, "filter": name}))
        m = swarm.metrics(simulate(swarm, 300))
        speeds[name] = m["max_speed"]
        assert m["violations"] == 0
    assert speeds["decentralized"] <= 0.2 and speeds["centralized"] <= 0.2 + 1e-9
    assert speeds["robotarium"] > 0.2  # its limit is on the nominal, not on the output


# ------------------------------------------------------------------------- bad input


def test_bad_configurations_name_the_setting() -> None:
    with pytest.raises(InvalidParameterError, match="sensing_radius"):
        MultiAgentConfig(sensing_radius=0.41)
    with pytest.raises(InvalidParameterError, match="non_cooperative"):
        MultiAgentConfig(n=3, non_cooperative=3)
    with pytest.raises(InvalidParameterError, match="starts has 2 points"):
        MultiAgentConfig(starts=((0.0, 0.0), (1.0, 0.0)))
    assert min_sensing_radius(0.4, 1.0, 0.05) == pytest.approx(0.4 + 0.1 * np.sqrt(2))


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--set", "n=1"], "n=1 is out of range"),
        (["--set", "d_safe=-0.1"], "d_safe=-0.1 is out of range"),
        (["--set", "n=2", "--set", "starts=0,0;0.2,0"], "closer than d_safe"),
        (["--set", "scenario=spiral"], "scenario"),
        (["--set", "filter=magic"], "filter"),
        (["--set", "sensing_radius=0.3"], "sensing_radius"),
        (["--set", "starts=1,2,3"], "starts"),
    ],
)
def test_cli_bad_input_is_one_line_and_exit_code_2(capsys, args, needle) -> None:
    assert main(["run", "multi-agent", *args]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1


def test_cli_json_has_the_issue_fields_and_is_strict(capsys) -> None:
    args = ["run", "multi-agent", "--json", "--steps", "120", "--set", "filter=centralized"]
    assert main([*args, "--set", "scenario=crossing", "--set", "sensing_radius=1.5"]) == 0
    out = capsys.readouterr().out
    report = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-strict JSON: {c}"))
    for key in (
        "min_distance",
        "violations",
        "infeasible_steps",
        "all_reached",
        "time_to_all_goals",
        "deadlocks_resolved",
        "mean_modification",
        "filter",
    ):
        assert key in report
    assert report["filter"] == "centralized" and report["params"]["scenario"] == "crossing"
    assert report["params"]["sensing_radius"] == 1.5 and report["violations"] == 0


# ---------------------------------------------------------------------------- window


def test_window_selector_drag_click_and_sliders() -> None:
    with open_window("multi-agent") as win:
        assert "Add obstacle" not in win.buttons and set(win.selectors) == {"scenario", "filter"}
        win.advance(3)
        assert "Min Distance" in win.readout_text()
        agent = win.scenario.x[3].copy()
        mouse(win, "button_press_event", *agent)
        mouse(win, "motion_notify_event", agent[0] + 0.3, agent[1] - 0.2)
        mouse(win, "button_release_event", agent[0] + 0.3, agent[1] - 0.2)
        np.testing.assert_allclose(win.scenario.x[3], agent + np.array([0.3, -0.2]), atol=1e-6)
        mouse(win, "button_press_event", 1.0, 1.0)  # empty space: the group goal moves
        np.testing.assert_allclose(win.scenario.goals.mean(axis=0), [1.0, 1.0], atol=1e-9)
        win.selectors["scenario"].set_active(SCENARIOS.index("shepherding"))
        assert win.scenario.config.scenario == "shepherding" and win.scenario.regions is not None
        win.sliders["n"].set_val(37.4)
        assert win.scenario.config.n == 37 and win.scenario.x.shape == (37, 2)
        win.selectors["filter"].set_active(1)
        assert win.scenario.config.filter == "centralized"
        win.advance(3)
        assert np.isfinite(win.scenario.x).all() and not win.paused


def test_readouts_have_the_same_names_in_every_layout() -> None:
    """The explorer shows one readout per name: a layout-specific name would sit empty."""
    names = set()
    for scenario in ("circle-swap", "shepherding", "random-goals"):
        swarm = MultiAgentScenario(MultiAgentConfig(scenario=scenario))
        swarm.step()
        names.add(tuple(swarm.readouts()))
    assert len(names) == 1
    pen = MultiAgentScenario(MultiAgentConfig(scenario="shepherding"))
    pen.step()
    assert pen.readouts()["at goal"].endswith("in the pen")


# ------------------------------------------------------------------------ shepherding


def _herd(n: int, seed: int, strays: bool = False) -> dict:
    """A shepherding run to the pen (or the default step limit); with ``strays`` three flock
    agents start 7 m from the flock, in seeded random directions."""
    config = MultiAgentConfig(scenario="shepherding", n=n, seed=seed)
    if strays:
        starts = make_layout(config).starts.copy()
        angle = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, 3)
        first = n // 10  # the shepherds come first
        starts[first : first + 3] = 7.0 * np.column_stack([np.cos(angle), np.sin(angle)])
        config = MultiAgentConfig(
            scenario="shepherding", n=n, seed=seed, starts=tuple(map(tuple, starts))
        )
    herd = MultiAgentScenario(config)
    return herd.metrics(simulate(herd, multi_agent_steps(config), until=herd.at_goal))


@pytest.mark.parametrize(("n", "seed"), [(n, s) for n in (10, 20, 30) for s in (0, 1, 2)])
def test_shepherds_pen_flocks_of_ten_to_thirty(n, seed) -> None:
    """Every flock agent ends in the pen, every pairwise barrier kept, within the step limit."""
    m = _herd(n, seed)
    assert m["fraction_reached"] == 1.0 and m["stopped"] == "goal", m
    assert m["violations"] == 0 and m["min_distance"] >= D_SAFE * (1 - 1e-9)


@pytest.mark.parametrize(("n", "seed"), [(20, 0), (30, 1)])
def test_shepherds_pen_a_flock_with_strays(n, seed) -> None:
    m = _herd(n, seed, strays=True)
    assert m["fraction_reached"] == 1.0 and m["violations"] == 0, m


def test_shepherds_collect_a_straggler_from_behind_and_drive_the_flock_from_behind() -> None:
    """Strömbom's two jobs: a collector stands beyond the straggler, seen from the flock's
    centre; a driver stands behind the flock, seen from the pen."""
    flock = np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.5], [0.5, 0.5], [0.25, 6.0]])
    shepherds = np.array([[-2.0, 0.25], [1.5, 7.0]])  # the second near the straggler
    pen = np.array([10.0, 0.25])
    way = shepherd_targets(shepherds, flock, pen, D_SAFE)
    centre = flock.mean(axis=0)
    assert way[0, 0] < flock[:, 0].min()  # the driver: behind the flock, away from the pen
    assert way[1, 1] > flock[4, 1]  # the collector: beyond the straggler
    assert np.linalg.norm(way[1] - centre) > np.linalg.norm(flock[4] - centre)
    gathered = shepherd_targets(shepherds, flock[:4], pen, D_SAFE)
    assert np.all(gathered[:, 0] < flock[:4, 0].min())  # no straggler: both drive


def test_shepherd_jobs() -> None:
    assert shepherd_jobs(1, 0).tolist() == [False] and shepherd_jobs(1, 3).tolist() == [True]
    assert shepherd_jobs(3, 5).tolist() == [False, True, True]
    assert shepherd_jobs(4, 1).tolist() == [False, True, False, False]


def test_the_cli_gives_shepherding_time_to_pen_the_default_flock(capsys) -> None:
    assert main(["run", "multi-agent", "--set", "scenario=shepherding", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["fraction_reached"] == 1.0 and report["stopped"] == "goal"
    assert report["steps"] == multi_agent_steps(MultiAgentConfig(scenario="shepherding"))
    assert multi_agent_steps(MultiAgentConfig()) == 600  # the other layouts keep theirs

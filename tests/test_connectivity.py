"""Demo 7: the smooth Laplacian, the corrected matrix barrier, the three filters, the runs.

The exact MCBF filter is checked against an independent interior-point solver (CVXOPT's
``coneqp``) on the same problem, written without any of :mod:`cbfdocs.matrix`'s plumbing.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from windows import open_window

from cbfdocs.cli import main
from cbfdocs.connectivity import (
    connectivity_barrier,
    connectivity_lmi,
    edge_weights,
    eigenstep_filter,
    fiedler_gradient,
    laplacian,
    laplacian_jacobian,
    mcbf_filter,
    on_complement,
    scalar_lambda2_filter,
    state_rows,
)
from cbfdocs.errors import InvalidParameterError
from cbfdocs.matrix import AffineMatrix, lmi_filter
from cbfdocs.scenarios.connectivity import (
    ONG2025_PRESET,
    ConnectivityConfig,
    ConnectivityScenario,
    multiplicity_instants,
)
from cbfdocs.sim import simulate
from cbfdocs.status import SafetyStatus

GAINS = dict(R=1.3, eps=0.1, c_alpha=3.0, d_safe=0.5, alpha=2.0)


def connected_team(rng: np.random.Generator, n: int) -> np.ndarray:
    """Random positions of a connected team, agents at least 0.55 m apart."""
    while True:
        x = [np.zeros(2)]
        while len(x) < n:
            base = x[rng.integers(len(x))]
            angle = rng.uniform(0, 2 * np.pi)
            point = base + rng.uniform(0.6, 1.15) * np.array([np.cos(angle), np.sin(angle)])
            if min(np.linalg.norm(point - p) for p in x) > 0.55:
                x.append(point)
        team = np.array(x)
        if np.linalg.eigvalsh(laplacian(team, 1.3))[1] > 0.12:
            return team


# ------------------------------------------------------------------------ the model


@pytest.mark.parametrize("seed", range(5))
def test_laplacian_jacobian_matches_finite_differences(seed) -> None:
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1.0, 1.0, (6, 2))
    R, h = 1.3, 1e-6
    dL = laplacian_jacobian(x, R)
    for k in range(12):
        step = np.zeros(12)
        step[k] = h
        plus = laplacian((x.ravel() + step).reshape(6, 2), R)
        minus = laplacian((x.ravel() - step).reshape(6, 2), R)
        np.testing.assert_allclose(dL[k], (plus - minus) / (2 * h), atol=1e-7)
        assert np.allclose(dL[k] @ np.ones(6), 0.0)


def test_edge_weight_reaches_zero_with_zero_slope_at_R() -> None:
    R = 1.3
    for d in (R - 1e-4, R, R + 1e-4):
        w, s = edge_weights(np.array([[0.0, 0.0], [d, 0.0]]), R)
        assert abs(w[0, 1]) < 1e-7 and abs(s[0, 1]) < 1e-3
    w, _ = edge_weights(np.array([[0.0, 0.0], [0.5, 0.0]]), R)
    assert w[0, 1] == pytest.approx(np.exp((1 - 0.25 / R**2) ** 2) - 1)


@pytest.mark.parametrize("seed", range(40))
def test_corrected_barrier_is_psd_exactly_when_lambda2_reaches_eps(seed) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 9))
    x = rng.uniform(-1.2, 1.2, (n, 2))
    L = laplacian(x, 1.3)
    lam2 = np.linalg.eigvalsh(L)[1]
    for eps in (0.5 * lam2, lam2 * (1 + 1e-6), lam2 * (1 - 1e-6), 2 * lam2, 0.05):
        if eps <= 0 or eps >= n:
            continue
        H = connectivity_barrier(L, eps)
        psd = np.linalg.eigvalsh(H)[0] >= -1e-12
        assert psd == (lam2 >= eps - 1e-12), (lam2, eps)


def test_cbf_lab_barrier_is_singular_along_ones_so_the_margin_lmi_is_infeasible() -> None:
    x = connected_team(np.random.default_rng(3), 5)
    rows = state_rows(x, **{k: GAINS[k] for k in ("R", "eps", "d_safe", "alpha")})
    eps, n = GAINS["eps"], 5
    H_lab = rows.L + (eps / n) * np.ones((n, n)) - eps * np.eye(n)
    assert abs(np.ones(n) @ H_lab @ np.ones(n)) < 1e-12
    for delta in (1e-3, 0.1):
        lmi = AffineMatrix(GAINS["c_alpha"] * H_lab - delta * np.eye(n), rows.dL)
        assert not lmi_filter(np.zeros(2 * n), lmi).feasible
    fixed = AffineMatrix(GAINS["c_alpha"] * rows.H - 0.1 * np.eye(n), rows.dL)
    assert lmi_filter(np.zeros(2 * n), fixed).feasible


def test_the_lmi_on_the_complement_of_ones_has_the_same_feasible_inputs() -> None:
    rng = np.random.default_rng(0)
    x = connected_team(rng, 6)
    lmi = connectivity_lmi(state_rows(x, R=1.3, eps=0.1, d_safe=0.5, alpha=2.0), 3.0)
    small = on_complement(lmi)
    agree = 0
    for _ in range(300):
        u = rng.normal(scale=0.4, size=12)
        assert (lmi.min_eigenvalue(u) >= 0) == (small.min_eigenvalue(u) >= 0)
        agree += lmi.min_eigenvalue(u) >= 0
    assert 0 < agree < 300  # both kinds of input were drawn


# ------------------------------------------------------------------------ the filters


def reference_mcbf(x, u_nom, pinned) -> np.ndarray:
    """min |u - u_nom|^2 s.t. sum_k u_k dL_k + c H >= 0 and the collision rows, pinned
    inputs fixed, solved by CVXOPT's coneqp with the full LMI (vectorised column by column)."""
    cvxopt = pytest.importorskip("cvxopt")
    from cvxopt import solvers

    n = x.shape[0]
    L = laplacian(x, GAINS["R"])
    dL = laplacian_jacobian(x, GAINS["R"])
    H = L + np.ones((n, n)) - GAINS["eps"] * np.eye(n)
    diff = x[:, None] - x[None]
    i, j = np.triu_indices(n, k=1)
    G_rows = np.zeros((i.size, 2 * n))
    for r, (a, b) in enumerate(zip(i, j, strict=True)):
        G_rows[r, 2 * a : 2 * a + 2] = 2 * diff[a, b]
        G_rows[r, 2 * b : 2 * b + 2] = -2 * diff[a, b]
    h_pair = np.sum(diff[i, j] ** 2, axis=1) - GAINS["d_safe"] ** 2
    free = np.ones(2 * n, bool)
    for p in pinned:
        free[2 * p : 2 * p + 2] = False
    u0 = u_nom.ravel()
    m = int(free.sum())
    const = GAINS["c_alpha"] * H + np.einsum("k,kab->ab", u0[~free], dL[~free])
    G = np.vstack([-G_rows[:, free], -dL[free].reshape(m, n * n).T])
    h = np.concatenate([GAINS["alpha"] * h_pair + G_rows[:, ~free] @ u0[~free], const.ravel()])
    dims = {"l": i.size, "q": [], "s": [n]}
    for tol in (1e-13, 1e-12, 1e-11, 1e-10):  # the tightest tolerance at which coneqp completes
        solvers.options.update(show_progress=False, abstol=tol, reltol=tol, feastol=tol)
        solvers.options["maxiters"] = 300
        try:
            sol = solvers.coneqp(
                cvxopt.matrix(np.eye(m)),
                cvxopt.matrix(-u0[free]),
                cvxopt.matrix(G),
                cvxopt.matrix(h),
                dims,
            )
        except (ArithmeticError, ValueError):
            continue
        if sol["status"] != "optimal":
            continue
        out = u0.copy()
        out[free] = np.array(sol["x"]).ravel()
        return out.reshape(n, 2)
    pytest.fail("the reference solver failed at every tolerance")


@pytest.mark.parametrize("seed", range(12))
def test_mcbf_filter_matches_an_independent_sdp_solver(seed) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 8))
    x = connected_team(rng, n)
    u_nom = rng.normal(scale=2.0, size=(n, 2))  # pulls hard, so the LMI is active
    pinned = [0] if seed % 2 else []
    res = mcbf_filter(x, u_nom, pinned=pinned, **GAINS)
    assert res.feasible
    np.testing.assert_allclose(res.u, reference_mcbf(x, u_nom, pinned), atol=1e-6)
    assert res.lmi_min_eigenvalue >= -1e-7 and res.collision_slack >= -1e-7
    np.testing.assert_array_equal(res.u[pinned], u_nom[pinned])


def test_the_lmi_is_active_in_the_reference_cases() -> None:
    """The comparison above is not between two unconstrained answers."""
    active = 0
    for seed in range(12):
        rng = np.random.default_rng(seed)
        n = int(rng.integers(3, 8))
        x = connected_team(rng, n)
        u_nom = rng.normal(scale=2.0, size=(n, 2))
        res = mcbf_filter(x, u_nom, pinned=[0] if seed % 2 else [], **GAINS)
        active += not np.allclose(res.u, u_nom, atol=1e-6)
    assert active >= 8


def test_infeasible_is_a_status_and_every_agent_stops() -> None:
    # agent 2 is dragged out of range: lambda_2 = 0 and no input can raise it
    x = np.array([[0.0, 0.0], [0.8, 0.0], [5.0, 0.0]])
    res = mcbf_filter(x, np.ones((3, 2)), **GAINS)
    assert not res.feasible
    np.testing.assert_array_equal(res.u, 0.0)
    scenario = ConnectivityScenario(ConnectivityConfig(n=3))
    scenario.move_agent(2, (6.0, 0.0))
    record = scenario.step()
    assert record.agent_status is not None
    assert not record.qp_feasible and record.status == SafetyStatus.VIOLATED
    assert np.all(np.isfinite(scenario.x))


def test_scalar_row_is_the_gradient_where_lambda2_is_simple() -> None:
    x = connected_team(np.random.default_rng(4), 5)
    rows = state_rows(x, R=1.3, eps=0.1, d_safe=0.5, alpha=2.0)
    assert rows.eigenvalues[2] - rows.eigenvalues[1] > 1e-3
    grad, h = fiedler_gradient(rows), 1e-6
    for k in range(10):
        step = np.zeros(10)
        step[k] = h
        up = np.linalg.eigvalsh(laplacian((x.ravel() + step).reshape(5, 2), 1.3))[1]
        down = np.linalg.eigvalsh(laplacian((x.ravel() - step).reshape(5, 2), 1.3))[1]
        assert grad[k] == pytest.approx((up - down) / (2 * h), abs=1e-6)


def test_eigenstep_leaves_the_lmi_violated_where_the_exact_filter_does_not() -> None:
    broken = 0
    for seed in range(10):
        rng = np.random.default_rng(seed)
        x = connected_team(rng, 5)
        u_nom = rng.normal(scale=2.0, size=(5, 2))
        step = eigenstep_filter(x, u_nom, **GAINS)
        exact = mcbf_filter(x, u_nom, **GAINS)
        broken += step.lmi_min_eigenvalue < -1e-6 or step.collision_slack < -1e-6
        assert exact.lmi_min_eigenvalue >= -1e-7
    assert broken >= 3


# ------------------------------------------------------------------------ the runs


def ong2025(filter_name: str, **changes) -> dict:
    config = ConnectivityConfig(**{**ONG2025_PRESET, "filter": filter_name, **changes})
    scenario = ConnectivityScenario(config)
    return scenario.metrics(simulate(scenario, 1000, until=scenario.at_goal))


@pytest.fixture(scope="module")
def ong_runs() -> dict[str, dict]:
    return {name: ong2025(name) for name in ("mcbf", "scalar-lambda2", "eigen-step")}


def test_ong2025_mcbf_keeps_the_team_connected_and_apart(ong_runs) -> None:
    m = ong_runs["mcbf"]
    assert m["infeasible_steps"] == 0 and m["collision_violations"] == 0
    assert m["min_distance"] >= 0.5
    # with the authors' delta = 0 the Euler step lets lambda_2 slip by O(dt) below eps
    assert 0.0998 < m["min_lambda2"] < 0.1
    assert ong2025("mcbf", delta=0.01)["connectivity_violations"] == 0
    assert len(m["lambda_meetings"]) >= 2  # lambda_2 and lambda_3 meet during the run


def test_scalar_lambda2_cbf_violates_and_chatters_where_mcbf_does_not(ong_runs) -> None:
    mcbf, scalar = ong_runs["mcbf"], ong_runs["scalar-lambda2"]
    assert scalar["connectivity_violations"] > 100
    assert scalar["min_lambda2"] < 0.08
    assert scalar["max_input_jump"] > 5 * mcbf["max_input_jump"]
    assert scalar["input_total_variation"] > 5 * mcbf["input_total_variation"]


def test_eigenstep_breaks_the_lmi_and_collides_in_ong2025(ong_runs) -> None:
    m = ong_runs["eigen-step"]
    assert m["lmi_violated_steps"] > 100 and m["collision_violations"] > 0


def test_mcbf_keeps_50_random_teams_connected_and_apart() -> None:
    worst_lambda, worst_distance = np.inf, np.inf
    for seed in range(50):
        n = 3 + seed % 6
        config = ConnectivityConfig(n=n, seed=seed, duration=2.5)
        scenario = ConnectivityScenario(config)
        m = scenario.metrics(simulate(scenario, 300, until=scenario.at_goal))
        assert m["connectivity_violations"] == 0, (seed, m["min_lambda2"])
        assert m["collision_violations"] == 0, (seed, m["min_distance"])
        assert m["infeasible_steps"] == 0, seed
        worst_lambda = min(worst_lambda, m["min_lambda2"])
        worst_distance = min(worst_distance, m["min_distance"])
    assert worst_lambda >= 0.1 and worst_distance >= 0.5
    assert worst_lambda < 0.11  # the waypoints pull the teams to the margin


def test_multiplicity_instants_are_local_minima_of_the_gap() -> None:
    t = np.linspace(0, 1, 11)
    gap = np.array([1, 0.5, 1e-4, 0.5, 1, 1, 0.2, 5e-4, 0.3, 1, 1.0])
    np.testing.assert_allclose(multiplicity_instants(t, gap), [0.2, 0.7])


# ------------------------------------------------------------------------ the CLI


def test_cli_json_has_the_metrics(capsys) -> None:
    assert main(["run", "connectivity", "--set", "duration=0.5", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for key in (
        "min_lambda2",
        "connectivity_violations",
        "min_distance",
        "max_input_jump",
        "input_total_variation",
        "infeasible_steps",
        "filter",
    ):
        assert key in report
    assert report["filter"] == "mcbf" and report["connectivity_violations"] == 0


@pytest.mark.parametrize(
    ("option", "word"),
    [
        ("R=0", "R"),
        ("R=-1", "R"),
        ("eps=0", "eps"),
        ("eps=-0.1", "eps"),
        ("n=1", "n"),
        ("starts=0,0;3,0;0.7,0", "disconnected"),
        ("n=20", "lambda_2"),  # with eps = 5 below
    ],
)
def test_bad_input_exits_2_with_one_line(option, word, capsys) -> None:
    extra = ["--set", "eps=5"] if option == "n=20" else []
    if option.startswith("starts"):
        extra = ["--set", "n=3"]
    assert main(["run", "connectivity", *extra, "--set", option]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and word in err and "Traceback" not in err


def test_ong2025_needs_five_agents() -> None:
    with pytest.raises(InvalidParameterError, match="out of range"):
        ConnectivityConfig(scenario="ong2025", n=6)


def test_scalar_filter_is_a_qp_with_the_same_collision_rows() -> None:
    x = np.array([[0.0, 0.0], [0.52, 0.0], [0.26, 0.45]])
    u_nom = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 0.0]])  # agents 0 and 1 close in
    for f in (mcbf_filter, scalar_lambda2_filter):
        res = f(x, u_nom, **GAINS)
        assert res.feasible and res.collision_slack >= -1e-7


# ------------------------------------------------------------------------ the window


def test_window_shows_lambda2_and_edges_and_takes_sliders_and_drags() -> None:
    with open_window("connectivity", dpi=50) as window:
        window.advance(20)
        text = window.readout_text()
        assert "lambda_2" in text and "edges" in text
        lam2 = float(text.split("lambda_2")[1].split()[0])
        assert lam2 >= 0.1
        window.sliders["n"].set_val(9)
        assert window.scenario.n_agents == 9
        window.scenario.move_agent(3, (8.0, 8.0))  # out of range: a status, not an error
        window.advance(3)
        assert not window.paused and np.all(np.isfinite(window.scenario.x))
        assert window.scenario.last.status == SafetyStatus.VIOLATED
        label = window.overlay.label.get_text()
        assert label.startswith("λ2 = 0.000")


def test_a_refused_layout_leaves_the_running_team_alone() -> None:
    scenario = ConnectivityScenario(ConnectivityConfig(n=4))
    simulate(scenario, 5)
    before = scenario.x.copy()
    with pytest.raises(InvalidParameterError, match="lambda_2"):
        scenario.set_params(n=20, eps=3.0)  # no start cluster of 20 reaches lambda_2 >= 3
    assert scenario.config.n == 4 and np.array_equal(scenario.x, before)
    scenario.step()


def test_lmi_filter_rows_agree_between_the_sdp_and_diagonal_paths() -> None:
    """The extra linear rows of cbfdocs.matrix.lmi_filter (added for this demo)."""
    rng = np.random.default_rng(5)
    binding = 0
    for _ in range(10):
        slopes = np.array([np.diag(rng.normal(size=3)) for _ in range(4)])
        lmi = AffineMatrix(np.diag(rng.uniform(-1.0, 0.2, 3)), slopes)
        G, c = rng.normal(size=(2, 4)), rng.uniform(-1.0, 0.5, 2)
        u_nom = rng.normal(size=4)
        sdp = lmi_filter(u_nom, lmi, solver="sdp", rows=(G, c), lower=-3, upper=3)
        diag = lmi_filter(u_nom, lmi, solver="diagonal", rows=(G, c), lower=-3, upper=3)
        assert sdp.feasible == diag.feasible
        if diag.feasible:
            np.testing.assert_allclose(sdp.u, diag.u, atol=1e-6)
            assert np.all(G @ diag.u >= c - 1e-9)
            free = lmi_filter(u_nom, lmi, solver="diagonal", lower=-3, upper=3)
            binding += free.feasible and not np.allclose(free.u, diag.u, atol=1e-6)
    assert binding >= 3

"""The exact safety filter against qpsolvers backends, KKT conditions, batching, failures."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cbfdocs.errors import InvalidParameterError, InvalidShapeError, UnknownNameError
from cbfdocs.qp import (
    QPStatus,
    closed_form_projection,
    project,
    project_sparse,
    qpsolvers_backends,
    sequential_projection,
)

REFERENCE = "quadprog" if "quadprog" in qpsolvers_backends() else "daqp"
SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def feasible_problem(seed: int, n: int, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A random problem whose constraints contain a known interior point."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(m, n))
    x_feasible = rng.normal(size=n)
    b = A @ x_feasible - rng.uniform(0.0, 1.0, size=m)
    u_nom = 3.0 * rng.normal(size=n)
    return u_nom, A, b


@SETTINGS
@given(seed=st.integers(0, 2**31), n=st.sampled_from([2, 3]), m=st.integers(1, 50))
def test_agrees_with_qpsolvers_backend(seed, n, m):
    u_nom, A, b = feasible_problem(seed, n, m)
    exact = project(u_nom, A, b)
    reference = project(u_nom, A, b, solver=REFERENCE)
    assert exact.status is QPStatus.SOLVED and reference.status is QPStatus.SOLVED
    np.testing.assert_allclose(exact.u, reference.u, atol=1e-8)


@SETTINGS
@given(
    seed=st.integers(0, 2**31),
    n=st.sampled_from([2, 3]),
    m=st.integers(1, 30),
    bound=st.floats(0.5, 5.0),
)
def test_box_bounds_inside_the_qp_agree_with_backend(seed, n, m, bound):
    u_nom, A, b = feasible_problem(seed, n, m)
    exact = project(u_nom, A, b, lower=-bound, upper=bound)
    reference = project(u_nom, A, b, lower=-bound, upper=bound, solver="daqp")
    assert bool(exact.feasible) == bool(reference.feasible)
    if exact.feasible:
        np.testing.assert_allclose(exact.u, reference.u, atol=1e-8)
        assert np.all(np.abs(exact.u) <= bound + 1e-12)


# ------------------------------------------------------------ the slack QP, any weight


def slack_problem(
    seed: int, n: int, m: int, scaled: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows that need not have a common point; with ``scaled``, row norms over six decades."""
    rng = np.random.default_rng(seed)
    scale = 10.0 ** rng.uniform(-3, 3, size=(m, 1)) if scaled else np.ones((m, 1))
    A = rng.normal(size=(m, n)) * scale
    b = 3.0 * rng.normal(size=m) * scale[:, 0]
    return 2.0 * rng.normal(size=n), A, b


def slack_objective(res: Any, u_nom: np.ndarray, rho: float) -> float:
    return float(0.5 * np.sum((res.u - u_nom) ** 2) + 0.5 * rho * res.delta**2)


def best_reference(u_nom, A, b, rho, box) -> Any:
    """The lowest-objective answer of daqp and quadprog among those that hold every row to
    1e-12 of the problem's scale (a backend sometimes returns a point that breaks a row by
    1e-7 and so has a lower objective than the true optimum)."""
    scale = 1.0 + np.abs(b).max() + np.abs(A).sum()
    best = None
    for name in ("daqp", "quadprog"):
        res = project(u_nom, A, b, rho=rho, solver=name, **box)
        if not res.feasible or np.max(b - A @ res.u - res.delta) > 1e-12 * scale:
            continue
        if best is None or slack_objective(res, u_nom, rho) < slack_objective(best, u_nom, rho):
            best = res
    return best


@SETTINGS
@given(
    seed=st.integers(0, 2**31),
    n=st.sampled_from([1, 2, 3]),
    m=st.integers(1, 16),
    log_rho=st.floats(-3.0, 10.0),
    bound=st.sampled_from([None, 0.3, 1.5]),
    scaled=st.booleans(),
)
def test_slack_qp_is_exact_for_every_weight(seed, n, m, log_rho, bound, scaled):
    """rho from 1e-3 to 1e10 (log-uniform), with and without a box that binds, rows of very
    different scales: the exact path answers by itself, holds every row, and its objective is
    the backends' to 1e-9 relative (its input theirs to 1e-6 while rho <= 1e5)."""
    rho = 10.0**log_rho
    u_nom, A, b = slack_problem(seed, n, m, scaled)
    box = {} if bound is None else {"lower": -bound, "upper": bound}
    exact = project(u_nom, A, b, rho=rho, **box)
    assert exact.solver == "exact"  # the backend rescue was not needed
    assert exact.status is QPStatus.SOLVED  # a slack problem always has a solution
    assert np.all(np.isfinite(exact.u)) and exact.delta >= 0
    assert np.all(A @ exact.u + exact.delta >= b - 1e-9 * (np.abs(b) + np.abs(A).sum(1)))
    if bound is not None:
        assert np.all(np.abs(exact.u) <= bound)
    reference = best_reference(u_nom, A, b, rho, box)
    if reference is None:
        return
    f_exact = slack_objective(exact, u_nom, rho)
    f_reference = slack_objective(reference, u_nom, rho)
    assert f_exact <= f_reference + 1e-9 * (1.0 + f_reference)
    if rho <= 1e5:  # beyond, rho delta^2 dominates and the backends' own u is looser than 1e-6
        np.testing.assert_allclose(exact.u, reference.u, atol=1e-6)


def test_large_slack_weight_regression():
    """The instance of the bug report: rho = 1e6 gave NaN and a false "infeasible"."""
    A = np.array([[-4.6, 1.1], [-9.4, -1.5], [-10.2, 2.5], [-14.2, 0.4]])
    b = np.array([8.98113687, 16.83660702, 18.30280918, 23.41526537])
    box = {"lower": -1.5, "upper": 1.5}
    compared = 0
    for rho in (1e6, 1e8, 1e10):
        res = project([1.5, 0.0], A, b, rho=rho, **box)
        assert res.status is QPStatus.SOLVED and res.solver == "exact"
        reference = best_reference(np.array([1.5, 0.0]), A, b, rho, box)
        if reference is not None:  # at 1e8 and beyond the backends may give up
            np.testing.assert_allclose(res.u, reference.u, atol=1e-8)
            np.testing.assert_allclose(res.delta, reference.delta, rtol=1e-9)
            compared += 1
    assert compared >= 1
    res = project([1.5, 0.0], A, b, lower=-1.5, upper=1.5, rho=1e6)
    np.testing.assert_allclose(res.u, [-1.5, 0.06655054], atol=1e-8)
    np.testing.assert_allclose(res.delta, 2.83643283, atol=1e-8)
    assert res.active == (1, 2)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.sampled_from([1, 2, 3]), log_rho=st.floats(-3, 10))
def test_batched_slack_problems_equal_single_calls(seed, n, log_rho):
    rho = 10.0**log_rho
    rng = np.random.default_rng(seed)
    N, m = 20, 8
    A = rng.normal(size=(N, m, n)) * 10.0 ** rng.uniform(-2, 2, size=(N, m, 1))
    b = 3.0 * rng.normal(size=(N, m))
    u_nom = 2.0 * rng.normal(size=(N, n))
    batch = project(u_nom, A, b, rho=rho, lower=-1.0, upper=1.0)
    assert batch.solver == "exact" and batch.feasible.all()
    for k in range(N):
        single = project(u_nom[k], A[k], b[k], rho=rho, lower=-1.0, upper=1.0)
        np.testing.assert_allclose(batch.u[k], single.u, atol=1e-12)
        np.testing.assert_allclose(batch.delta[k], single.delta, atol=1e-12 * (1 + single.delta))


def test_zero_rows_with_a_slack_set_the_slack():
    """A row no input can change (a = 0) is met by the slack alone: delta >= b."""
    res = project([0.2, 0.1], [[0.0, 0.0], [1.0, 0.0]], [2.0, 1.0], rho=5.0, upper=0.5)
    assert res.status is QPStatus.SOLVED
    # delta >= 2 from the zero row; the second row then holds with u = u_nom
    np.testing.assert_allclose(res.delta, 2.0, atol=1e-12)
    np.testing.assert_allclose(res.u, [0.2, 0.1], atol=1e-12)


def test_rescue_path_fills_in_what_the_search_leaves(monkeypatch):
    """If the exact search ever left a slack instance without an answer, a backend fills it
    in and the result says so in its solver name; a slack problem is never "infeasible"."""
    import cbfdocs.qp as qp

    kernel = qp._kernel()

    class LosingKernel:
        def __getattr__(self, name: str) -> Any:
            return getattr(kernel, name)

        @staticmethod
        def solve_batch(*args: Any) -> None:
            kernel.solve_batch(*args)
            args[-1][0] = False  # pretend the first instance found nothing

    monkeypatch.setattr(qp, "_kernel", lambda: LosingKernel())
    u_nom, A, b = slack_problem(3, 2, 6, False)
    res = project(np.stack([u_nom, u_nom]), np.stack([A, A]), np.stack([b, b]), rho=50.0)
    assert res.feasible.all() and res.solver.startswith("exact+")
    np.testing.assert_allclose(res.u[0], res.u[1], atol=1e-7)


@SETTINGS
@given(seed=st.integers(0, 2**31), n=st.sampled_from([2, 3]), m=st.integers(1, 50))
def test_kkt_conditions_hold(seed, n, m):
    u_nom, A, b = feasible_problem(seed, n, m)
    res = project(u_nom, A, b)
    slack = A @ res.u - b
    lam = res.multipliers
    assert np.all(slack >= -1e-9 * (1 + np.abs(b).max()))  # primal feasibility
    assert np.all(lam >= 0)  # dual feasibility
    np.testing.assert_allclose(res.u - u_nom, A.T @ lam, atol=1e-9)  # stationarity
    np.testing.assert_allclose(lam * slack, 0.0, atol=1e-9)  # complementarity
    assert set(res.active) == set(np.flatnonzero(lam > 0).tolist())


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.sampled_from([2, 3]), m=st.integers(0, 12))
def test_batched_call_equals_per_instance_calls(seed, n, m):
    rng = np.random.default_rng(seed)
    N = 25
    A = rng.normal(size=(N, m, n))
    b = rng.normal(size=(N, m))
    u_nom = rng.normal(size=(N, n))
    batch = project(u_nom, A, b, lower=-1.5, upper=1.5)
    for k in range(N):
        single = project(u_nom[k], A[k], b[k], lower=-1.5, upper=1.5)
        assert bool(single.feasible) == bool(batch.feasible[k])
        if single.feasible:
            np.testing.assert_allclose(batch.u[k], single.u, atol=1e-12)
            assert batch.active[k] == single.active


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.sampled_from([2, 3]))
def test_infeasible_problems_are_reported(seed, n):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=n)
    A = np.vstack([a, -a, rng.normal(size=(3, n))])
    b = np.concatenate([[1.0, 1.0], rng.normal(size=3) - 10])  # a.u >= 1 and a.u <= -1
    res = project(rng.normal(size=n), A, b)
    assert res.status is QPStatus.INFEASIBLE
    assert np.all(np.isnan(res.u))
    assert project(rng.normal(size=n), A, b, solver=REFERENCE).status is QPStatus.INFEASIBLE


def test_box_that_excludes_the_half_space_is_infeasible():
    res = project([0.0, 0.0], [[1.0, 0.0]], [2.0], lower=-1.0, upper=1.0)
    assert res.status is QPStatus.INFEASIBLE


def test_unconstrained_and_nominal_cases():
    res = project([0.3, -0.2], np.zeros((0, 2)), np.zeros(0))
    np.testing.assert_array_equal(res.u, [0.3, -0.2])
    res = project([0.3, -0.2], [[1.0, 0.0]], [-5.0])
    np.testing.assert_array_equal(res.u, [0.3, -0.2])
    assert res.active == ()


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**31))
def test_closed_form_is_exact_for_one_constraint(seed):
    rng = np.random.default_rng(seed)
    a, u_nom, b = rng.normal(size=2), rng.normal(size=2), float(rng.normal())
    np.testing.assert_allclose(
        closed_form_projection(u_nom, a, b), project(u_nom, [a], [b]).u, atol=1e-12
    )


def test_sequential_projection_can_violate_an_earlier_row():
    A = np.array([[1.0, 0.0], [-1.0, 1.0]])
    b = np.array([0.0, 0.0])
    u = sequential_projection([-1.0, -2.0], A, b)
    assert A[0] @ u < b[0] - 1e-3  # the second projection undid the first
    exact = project([-1.0, -2.0], A, b)
    assert np.all(A @ exact.u >= b - 1e-12)


@pytest.mark.parametrize(
    ("kwargs", "error", "text"),
    [
        ({"u_nom": [1.0, np.nan], "A": [[1.0, 0.0]], "b": [0.0]}, InvalidShapeError, "u_nom"),
        ({"u_nom": [1.0, 0.0], "A": [[1.0, 0.0, 0.0]], "b": [0.0]}, InvalidShapeError, "A"),
        ({"u_nom": [1.0, 0.0], "A": [[1.0, 0.0]], "b": [0.0, 1.0]}, InvalidShapeError, "b"),
        (
            {"u_nom": [1.0, 0.0], "A": [[1.0, 0.0]], "b": [0.0], "rho": -1.0},
            InvalidParameterError,
            "rho",
        ),
        (
            {"u_nom": [1.0, 0.0], "A": [[1.0, 0.0]], "b": [0.0], "lower": 1.0, "upper": 0.0},
            InvalidParameterError,
            "lower",
        ),
        (
            {"u_nom": [1.0, 0.0], "A": [[1.0, 0.0]], "b": [0.0], "lower": [0.0, np.inf]},
            InvalidParameterError,
            "lower must be < inf",
        ),
        (
            {"u_nom": [1.0, 0.0], "A": [[1.0, 0.0]], "b": [0.0], "upper": -np.inf},
            InvalidParameterError,
            "upper must be > -inf",
        ),
        (
            {"u_nom": [1.0, 0.0], "A": [[1.0, 0.0]], "b": [0.0], "solver": "nope"},
            UnknownNameError,
            "solver",
        ),
        (
            {"u_nom": np.zeros(4), "A": np.zeros((1, 4)), "b": [0.0], "solver": "exact"},
            InvalidParameterError,
            "dimension",
        ),
    ],
)
def test_bad_input_is_named(kwargs, error, text):
    with pytest.raises(error, match=text):
        project(**kwargs)


def test_large_inputs_go_through_a_named_backend():
    u_nom, A, b = feasible_problem(3, 6, 8)
    res = project(u_nom, A, b)
    assert res.solver != "exact"
    np.testing.assert_allclose(res.u, project(u_nom, A, b, solver=REFERENCE).u, atol=1e-7)


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize(
    "backend", [b for b in ("daqp", "quadprog", "clarabel", "osqp") if b in qpsolvers_backends()]
)
def test_every_installed_backend_agrees_with_the_exact_solver(backend):
    for seed in range(40):
        u_nom, A, b = feasible_problem(seed, 2, 1 + seed % 12)
        exact = project(u_nom, A, b, lower=-3.0, upper=3.0)
        other = project(u_nom, A, b, lower=-3.0, upper=3.0, solver=backend)
        assert bool(exact.feasible) == bool(other.feasible), seed
        if exact.feasible:
            np.testing.assert_allclose(other.u, exact.u, atol=1e-7)


# ---------------------------------------------------------------- the planar (2-D) kernel


def degenerate_problem(seed: int, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A feasible 2-D problem built to trip an active-set method: repeated, scaled, opposite
    and zero rows, several of them through one point."""
    rng = np.random.default_rng(seed)
    directions = rng.normal(size=(3, 2))
    A = directions[rng.integers(0, 3, m)] * rng.choice([1.0, 2.5, -1.0], size=(m, 1))
    A[rng.random(m) < 0.15] = 0.0
    x_feasible = rng.normal(size=2)
    margin = rng.uniform(0.0, 1.0, m) * (rng.random(m) < 0.5)  # half the rows pass through it
    return 3.0 * rng.normal(size=2), A, A @ x_feasible - margin


def objective_gap(u_nom: np.ndarray, exact: np.ndarray, reference: np.ndarray) -> float:
    """How much larger the exact objective is than the reference's (relative)."""
    f_exact = 0.5 * np.sum((exact - u_nom) ** 2)
    f_reference = 0.5 * np.sum((reference - u_nom) ** 2)
    return float((f_exact - f_reference) / (1.0 + f_reference))


@SETTINGS
@given(seed=st.integers(0, 2**31), m=st.integers(1, 25))
def test_degenerate_planar_problems_are_solved_exactly(seed, m):
    u_nom, A, b = degenerate_problem(seed, m)
    exact = project(u_nom, A, b)
    assert exact.status is QPStatus.SOLVED
    assert np.all(A @ exact.u >= b - 1e-8 * (1 + np.abs(b).max()))
    reference = project(u_nom, A, b, solver="daqp")
    assert reference.status is QPStatus.SOLVED
    assert objective_gap(u_nom, exact.u, reference.u) <= 1e-8


@SETTINGS
@given(seed=st.integers(0, 2**31), m=st.integers(1, 10), rho=st.floats(0.1, 1e3))
def test_one_input_with_a_slack(seed, m, rho):
    rng = np.random.default_rng(seed)
    A, b, u_nom = rng.normal(size=(m, 1)), 2.0 * rng.normal(size=m), rng.normal(size=1)
    exact = project(u_nom, A, b, rho=rho, lower=-1.0, upper=1.0)
    reference = project(u_nom, A, b, rho=rho, lower=-1.0, upper=1.0, solver=REFERENCE)
    assert exact.status is QPStatus.SOLVED and exact.delta is not None
    np.testing.assert_allclose(exact.u, reference.u, atol=1e-8)
    np.testing.assert_allclose(exact.delta, reference.delta, atol=1e-8)


def planar_arrays(u_nom: np.ndarray, A: np.ndarray, b: np.ndarray) -> dict[str, Any]:
    """The kernel's working arrays of one 2-D problem, filled as ``solve_batch`` fills them."""
    from cbfdocs._qp_kernel import _planar_violation

    m = len(b)
    arrays = {
        "G": np.ascontiguousarray(A, dtype=float),
        "h": np.asarray(b, dtype=float).copy(),
        "w0": np.asarray(u_nom, dtype=float).copy(),
        "lam": np.zeros(m),
        "residual": np.empty(m),
        "step": np.empty(m),
        "norm2": np.empty(m),
    }
    arrays["atol"] = 1e-9 * (1 + np.abs(b).max() + np.linalg.norm(A) * np.linalg.norm(u_nom))
    a = arrays
    a["first"] = _planar_violation(
        a["G"], a["h"], m, a["w0"], a["atol"], a["lam"], a["residual"], a["step"], a["norm2"]
    )
    return arrays


@SETTINGS
@given(seed=st.integers(0, 2**31), m=st.integers(2, 30))
def test_planar_enumeration_alone_finds_the_optimum(seed, m):
    """The fallback that runs when the dual guess fails is exact on its own."""
    from cbfdocs._qp_kernel import _enumerate_planar

    u_nom, A, b = feasible_problem(seed, 2, m) if seed % 2 else degenerate_problem(seed, m)
    a = planar_arrays(u_nom, A, b)
    if a["first"] < 0:  # u_nom is feasible: nothing to enumerate
        return
    w = np.empty(2)
    found = _enumerate_planar(
        a["G"], a["h"], m, a["w0"], a["atol"], a["first"], w, a["lam"],
        a["residual"], a["step"], a["norm2"],
    )  # fmt: skip
    assert found
    np.testing.assert_allclose(w, project(u_nom, A, b, solver="daqp").u, atol=1e-8)


def test_dual_guess_names_the_active_set_of_typical_filters():
    """The guess is what makes a batch cheap: it should almost never leave it to enumeration."""
    from cbfdocs._qp_kernel import _planar_dual_guess

    hits = tried = 0
    for seed in range(400):
        u_nom, A, b = feasible_problem(seed, 2, 1 + seed % 20)
        a = planar_arrays(u_nom, A, b)
        if a["first"] < 0:
            continue
        active = np.empty(2, dtype=np.int64)
        count = _planar_dual_guess(
            a["G"], a["h"], len(b), a["w0"], a["atol"], a["first"], a["step"], a["norm2"], active
        )
        tried += 1
        hits += count > 0 and set(active[:count].tolist()) == set(project(u_nom, A, b).active)
    assert tried > 300 and hits >= 0.99 * tried


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize(
    "backend", [b for b in ("daqp", "quadprog", "clarabel", "osqp") if b in qpsolvers_backends()]
)
def test_backends_take_half_open_boxes_and_a_slack_without_box(backend):
    """The backend path passes infinite bound entries through; the slack alone is bounded."""
    lower = np.array([-np.inf, -1.0])
    for seed in range(20):
        rng = np.random.default_rng(seed)
        A, b, u_nom = rng.normal(size=(5, 2)), 3.0 * rng.normal(size=5), rng.normal(size=2)
        exact = project(u_nom, A, b, lower=lower, upper=np.inf)
        other = project(u_nom, A, b, lower=lower, upper=np.inf, solver=backend)
        assert bool(exact.feasible) == bool(other.feasible), seed
        if exact.feasible:
            np.testing.assert_allclose(other.u, exact.u, atol=1e-7)
        slack = project(u_nom, A, b, rho=10.0, solver=backend)
        np.testing.assert_allclose(slack.u, project(u_nom, A, b, rho=10.0).u, atol=1e-7)


def random_sparse_problem(
    rng: np.random.Generator, n: int, m: int, feasible: bool
) -> tuple[np.ndarray, object, np.ndarray, float]:
    """Sparse rows around a point of the box (feasible), or with two opposite rows that
    no input meets (infeasible), and a nominal input far outside."""
    import scipy.sparse as sp

    u_max = 1.0
    point = rng.uniform(-u_max, u_max, n)
    rows = sp.random(m, n, density=min(1.0, 4.0 / n), random_state=rng, format="csr")
    rows = rows + sp.csr_matrix((np.ones(m), (np.arange(m), rng.integers(0, n, m))), (m, n))
    b = rows @ point - rng.exponential(0.01, m)
    if not feasible:
        k = int(rng.integers(0, n))
        e = sp.csr_matrix(([1.0, -1.0], ([0, 1], [k, k])), shape=(2, n))
        rows = sp.vstack([rows, e], format="csr")
        b = np.append(b, [0.6, -0.4])  # u_k >= 0.6 and u_k <= 0.4
    return rng.normal(0.0, 3.0, n), rows, b, u_max


@pytest.mark.parametrize("solver", ["clarabel", "osqp", "cvxopt", "daqp"])
def test_project_sparse_answers_feasible_problems_and_certifies_infeasible_ones(solver):
    """Never a false "infeasible": a feasible problem (a point of the box meets every row)
    gets a checked answer, whatever the backend; an infeasible one is reported as such."""
    from scipy.optimize import linprog

    rng = np.random.default_rng(11)
    for trial in range(12):
        feasible = trial % 3 != 0
        u_nom, rows, b, u_max = random_sparse_problem(rng, 30, 40, feasible)
        res = project_sparse(u_nom, rows, b, lower=-u_max, upper=u_max, solver=solver)
        assert bool(res.feasible) == feasible, (solver, trial)
        lp = linprog(np.zeros(30), A_ub=-rows, b_ub=-b, bounds=(-u_max, u_max), method="highs")
        assert (lp.status == 0) == feasible
        if feasible:
            assert np.all(rows @ res.u - b >= -1e-6 * (1 + np.abs(b)))
            assert np.all(np.abs(res.u) <= u_max + 1e-6)


def test_project_sparse_retries_when_the_backend_stops_short(monkeypatch):
    """A backend that gives up on a feasible problem (clarabel's "insufficient progress" at
    a tolerance it cannot reach) is asked again: the answer is still found."""
    import cbfdocs.qp as qp_module

    calls = []
    real = qp_module._solve_quietly

    def gives_up_once(problem, name, options=None):
        calls.append((name, options))
        if len(calls) == 1:
            raise RuntimeError("insufficient progress")
        return real(problem, name, options)

    monkeypatch.setattr(qp_module, "_solve_quietly", gives_up_once)
    u_nom, rows, b, u_max = random_sparse_problem(np.random.default_rng(2), 20, 20, True)
    res = project_sparse(u_nom, rows, b, lower=-u_max, upper=u_max, solver="clarabel")
    assert bool(res.feasible) and len(calls) == 2 and calls[1] == ("clarabel", {})

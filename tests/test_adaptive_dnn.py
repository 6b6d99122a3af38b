"""Demo 4: the DNN, its Jacobian, the estimator, the least-squares law, and the safety claims."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import torch
from layouts import random_obstacles, random_point
from windows import open_window

from cbfdocs.adaptive_cbf import (
    hold_steps,
    loss_rows,
    model_margin,
    predictor_bound_step,
    sampling_allowance,
)
from cbfdocs.cli import main, run_demo
from cbfdocs.drifts import GaussianBumps, RiverDrift, TeacherDrift, VortexDrift
from cbfdocs.errors import DefectError, InvalidParameterError
from cbfdocs.learning import (
    DNN,
    DerivativeEstimator,
    EstimatorBound,
    LeastSquaresAdaptation,
    NetworkShape,
    estimator_contraction,
    finite_difference_jacobian,
    soft_saturation,
)
from cbfdocs.params import apply_overrides, config_to_dict
from cbfdocs.scenarios.adaptive_dnn import AdaptiveDNNConfig, AdaptiveDNNScenario
from cbfdocs.sim import simulate
from cbfdocs.status import SafetyStatus

# ------------------------------------------------------------------------------- network


@pytest.mark.parametrize(("hidden", "blocks"), [(16, 1), (8, 0), (5, 3)])
def test_jacobian_matches_finite_differences(hidden, blocks):
    net = DNN(NetworkShape(2, 2, hidden, blocks), seed=hidden + blocks)
    rng = np.random.default_rng(0)
    for x in rng.uniform(-5, 5, (3, 2)):
        phi, jacobian = net.value_and_jacobian(x)
        numeric = finite_difference_jacobian(net, x)
        assert jacobian.shape == (2, net.n_params)
        np.testing.assert_allclose(jacobian.numpy(), numeric, atol=1e-8, rtol=1e-6)
        np.testing.assert_allclose(phi, net.value(x), rtol=1e-14, atol=1e-15)


def test_the_network_of_the_issue_has_354_parameters():
    assert NetworkShape(2, 2, 16, 1).n_params == 354
    assert DNN(NetworkShape(2, 2, 16, 1)).n_params == 354


def test_jacobian_is_that_of_the_saturated_output_far_out():
    """The soft saturation keeps the Jacobian defined and correct where a clip would not."""
    net = DNN(NetworkShape(2, 2, 8, 1), cap=0.05, seed=3)  # the cap bites everywhere
    x = np.array([4.0, -3.0])
    assert np.linalg.norm(net.value(x)) < 0.05
    np.testing.assert_allclose(
        net.value_and_jacobian(x)[1].numpy(), finite_difference_jacobian(net, x), atol=1e-9
    )


def test_soft_saturation_stays_inside_the_cap_and_is_nearly_the_identity_near_zero():
    y = np.random.default_rng(1).normal(size=(1000, 2)) * 30.0
    assert np.all(np.linalg.norm(soft_saturation(y, 10.0), axis=1) < 10.0)
    small = np.array([[1e-3, -2e-3]])
    np.testing.assert_allclose(soft_saturation(small, 10.0), small, rtol=1e-7)
    torch_y = torch.as_tensor(y)
    np.testing.assert_allclose(soft_saturation(torch_y, 10.0).numpy(), soft_saturation(y, 10.0))


def test_torch_and_numpy_paths_agree_on_a_batch():
    net = DNN(NetworkShape(2, 2, 16, 2), seed=4)
    x = np.random.default_rng(2).uniform(-6, 6, (50, 2))
    with torch.no_grad():
        expected = net.forward(torch.as_tensor(x)).numpy()
    np.testing.assert_allclose(net.value(x), expected, rtol=1e-13, atol=1e-15)


def test_he_initialisation_is_seeded_and_has_the_he_variance():
    shape = NetworkShape(2, 2, 64, 2)
    a, b, c = DNN.he_init(shape, 5), DNN.he_init(shape, 5), DNN.he_init(shape, 6)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    net = DNN(shape, a)
    hidden = net._np_views[2]  # a 64 x 64 weight matrix
    assert abs(hidden.std() / np.sqrt(2.0 / 64) - 1.0) < 0.05
    assert np.all(net._np_views[1] == 0.0)  # biases start at zero


def test_jacobian_follows_the_parameters_and_is_never_overwritten_by_the_next_call():
    """The Jacobian's weight copies are kept between calls: each call must refresh them."""
    net = DNN(NetworkShape(2, 2, 8, 1), seed=2)
    x, y = np.array([1.0, -2.0]), np.array([-3.0, 0.5])
    first = net.value_and_jacobian(x)[1]
    kept = first.clone()
    net.set_parameters(net.parameters() * 0.7 + 0.1)
    phi, moved = net.value_and_jacobian(x)
    np.testing.assert_allclose(moved.numpy(), finite_difference_jacobian(net, x), atol=1e-8)
    np.testing.assert_allclose(phi, net.value(x), rtol=1e-14, atol=1e-15)
    assert not np.allclose(moved.numpy(), kept.numpy())
    net.value_and_jacobian(y)
    assert torch.equal(first, kept)  # a returned Jacobian is the caller's


def test_setting_parameters_updates_both_paths_in_place():
    net = DNN(NetworkShape(2, 2, 8, 1), seed=1)
    x = np.array([1.0, 2.0])
    before = net.value(x)
    net.set_parameters(net.parameters() * 1.5)
    assert not np.allclose(net.value(x), before)
    np.testing.assert_allclose(net.value_and_jacobian(x)[0], net.value(x))


def test_weight_bounds_hold_on_random_points():
    net = DNN(NetworkShape(2, 2, 16, 2), seed=9)
    x = np.random.default_rng(3).uniform(-20, 20, (4000, 2))
    y = x[::-1] + np.random.default_rng(4).normal(scale=0.3, size=x.shape)
    phi_x, phi_y = net.value(x), net.value(y)
    assert np.max(np.linalg.norm(phi_x, axis=1)) <= net.output_bound()
    ratio = np.linalg.norm(phi_x - phi_y, axis=1) / np.linalg.norm(x - y, axis=1)
    assert ratio.max() <= net.lipschitz_bound()


# ------------------------------------------------------------------------------- estimator


def test_estimator_recovers_a_constant_drift_and_its_bound_holds():
    f = np.array([0.4, -0.3])
    h, k = 0.005, 20.0
    a = estimator_contraction(k, k, h)
    assert a < 1.0
    x, u = np.zeros(2), np.array([0.2, 0.1])
    est = DerivativeEstimator(k, k, x)
    bound = EstimatorBound(float(np.linalg.norm(f)))
    for _ in range(400):
        est.update(x, u, h)
        x = x + h * (u + f)
        bound.propagate(a, 1, h, 0.0, 1.0)
        z = np.hypot(np.linalg.norm(x - est.x_hat), np.linalg.norm(f - est.estimate(x)))
        assert z <= bound.value + 1e-12
    assert np.linalg.norm(est.estimate(x) - f) < 1e-3


def test_estimator_bound_holds_for_a_spatial_drift_in_the_scenario():
    for drift in ("vortex", "bumps", "teacher", "river"):
        robot = AdaptiveDNNScenario(AdaptiveDNNConfig(drift=drift, loss=()))
        traj = simulate(robot, 200)
        err, bound = traj.extras["estimation_error"], traj.extras["z_bar"]
        assert np.all(err <= bound * (1 + 1e-9)), drift
        assert err[-50:].max() < 0.1, drift  # and it is small once settled


def test_contraction_is_the_norm_of_the_error_step():
    for kx, kf, h in ((20, 20, 0.005), (5, 40, 0.01), (30, 2, 0.002)):
        M = np.array([[1 - h * kx, h], [-h, 1 - h * kf]])
        assert estimator_contraction(kx, kf, h) == pytest.approx(np.linalg.svd(M)[1][0])


# ------------------------------------------------------------------------------- least squares


def random_data(rng, p, n=2):
    return torch.as_tensor(rng.normal(size=(n, p))), rng.normal(size=n)


@pytest.mark.parametrize(("n", "k_theta"), [(2, 0.0), (2, 0.3), (1, 0.3), (3, 0.1)])
def test_riccati_step_equals_the_inverse_form(n, k_theta):
    rng = np.random.default_rng(0)
    p, dt = 30, 0.05
    law = LeastSquaresAdaptation(p, 2.0, 50.0, 1.0, k_theta, 1e6)
    theta = torch.as_tensor(rng.normal(size=p))
    for _ in range(20):
        J, r = random_data(rng, p, n)
        inv_before = np.linalg.inv(law.Gamma.numpy())
        lam = 1.0 - law.forgetting() * dt
        theta_before = theta.clone().numpy()
        law.step(theta, J, r, dt)
        expected = np.linalg.inv(lam * inv_before + dt * J.numpy().T @ J.numpy())
        np.testing.assert_allclose(law.Gamma.numpy(), expected, rtol=1e-9, atol=1e-12)
        # the data term and the weight decay, both with the updated gain
        step = dt * expected @ (J.numpy().T @ r - k_theta * theta_before)
        np.testing.assert_allclose(theta.numpy() - theta_before, step, rtol=1e-9, atol=1e-12)


def test_a_gain_that_lost_positive_definiteness_is_a_defect_not_a_wrong_step():
    law = LeastSquaresAdaptation(4, 1.0, 10.0, 0.0, 0.0, 10.0)
    law.Gamma.mul_(-1.0)  # only a bug can do this: the step keeps Gamma positive definite
    theta = torch.zeros(4, dtype=torch.float64)
    J = torch.eye(4, dtype=torch.float64)[:2] * 10.0
    with pytest.raises(DefectError, match="Gamma is not positive definite"):
        law.step(theta, J, np.ones(2), 0.1)
    assert torch.all(theta == 0.0)  # nothing was changed


def test_gamma_stays_symmetric_positive_definite_and_below_kappa0_over_a_long_run():
    rng = np.random.default_rng(1)
    p, dt = 60, 0.05
    law = LeastSquaresAdaptation(p, 1.0, 40.0, 2.0, 0.01, 3.0)
    theta = torch.as_tensor(rng.normal(size=p))
    basis = rng.normal(size=(5, p))  # data excite only 5 directions: the rest forget freely
    for k in range(3000):
        J = torch.as_tensor(rng.normal(size=(2, 5)) @ basis)
        law.step(theta, J, 5.0 * rng.normal(size=2), dt)
        if k % 500 == 0 or k == 2999:
            G = law.Gamma.numpy()
            assert np.abs(G - G.T).max() <= 1e-13 * np.abs(G).max()
            eig = np.linalg.eigvalsh(G)
            assert eig[0] > 0.0
            assert eig[-1] <= law.gamma_bound * (1 + 1e-9)
            assert law.gamma_bound <= law.kappa0 * (1 + 1e-12)
            assert float(torch.linalg.vector_norm(theta)) <= 3.0 * (1 + 1e-12)
    assert law.gamma_bound == pytest.approx(law.kappa0, rel=1e-3)  # forgetting reached it
    assert law.forgetting() < 1e-2 * law.beta0


def test_forgetting_and_weight_decay_do_what_they_say():
    p = 10
    law = LeastSquaresAdaptation(p, 1.0, 10.0, 1.0, 0.0, 100.0)
    theta = torch.ones(p, dtype=torch.float64)
    zero = torch.zeros((2, p), dtype=torch.float64)
    law.step(theta, zero, np.zeros(2), 0.1)  # no data: Gamma grows by 1/(1 - beta dt)
    assert law.gamma_bound == pytest.approx(1.0 / (1.0 - 0.1 * 0.9))
    decay = LeastSquaresAdaptation(p, 1.0, 10.0, 0.0, 0.5, 100.0)
    theta = torch.ones(p, dtype=torch.float64)
    decay.step(theta, zero, np.zeros(2), 0.1)
    np.testing.assert_allclose(theta.numpy(), 0.95)


def test_bad_knobs_are_refused():
    with pytest.raises(InvalidParameterError, match="kappa0"):
        LeastSquaresAdaptation(5, 2.0, 1.0, 0.0, 0.0, 1.0)
    with pytest.raises(InvalidParameterError, match="gain0"):
        LeastSquaresAdaptation(5, -1.0, 10.0, 0.0, 0.0, 1.0)


# ------------------------------------------------------------------------------- drifts


@pytest.mark.parametrize(
    "drift",
    [
        VortexDrift(0.7, (0.5, -0.2), 1.3),
        RiverDrift(0.9, 30.0, (1.0, 1.0), 0.8),
        GaussianBumps.random(4, speed=0.8, width=1.0),
        TeacherDrift(NetworkShape(2, 2, 16, 1), 11, 1.5),
    ],
    ids=["vortex", "river", "bumps", "teacher"],
)
def test_drifts_respect_their_stated_bounds(drift):
    rng = np.random.default_rng(5)
    x = rng.uniform(-10, 10, (5000, 2))
    y = x + rng.normal(scale=0.2, size=x.shape)
    fx, fy = drift.value(x), drift.value(y)
    assert np.linalg.norm(fx, axis=1).max() <= drift.bound
    ratio = np.linalg.norm(fx - fy, axis=1) / np.linalg.norm(x - y, axis=1)
    assert ratio.max() <= drift.lipschitz
    assert ratio.max() >= 0.3 * drift.lipschitz or isinstance(drift, TeacherDrift)


# ------------------------------------------------------------------------------- rows


def test_margin_bounds_the_unknown_term():
    rng = np.random.default_rng(6)
    for _ in range(500):
        grad = rng.normal(size=(3, 2))
        f, phi = rng.normal(size=2), rng.normal(size=2)
        err = rng.normal(size=2)
        z = float(np.linalg.norm(err)) * rng.uniform(1.0, 2.0)
        f_bar = float(np.linalg.norm(f)) * rng.uniform(1.0, 1.5)
        for form in ("scalar", "vector"):
            chi = model_margin(grad, phi, f + err, z, f_bar, 0.0, form)
            assert np.all(chi >= grad @ (f - phi) - 1e-12), form
        assert np.all(
            model_margin(grad, phi, f + err, z, f_bar, 0.0, "vector")
            <= model_margin(grad, phi, f + err, z, f_bar, 0.0, "scalar") + 1e-12
        )


def test_hold_steps_count_the_steps_where_holding_meets_the_loss_rows():
    rng = np.random.default_rng(7)
    for _ in range(40):
        centers = rng.uniform(-3, 3, (3, 2))
        radii = rng.uniform(0.3, 0.8, 3)
        X = np.array([0.0, 0.0])
        if np.any(np.linalg.norm(X - centers, axis=1) < radii + 0.3):
            continue
        phi, e0, L, f_bar, dt, gamma, u_max = (
            rng.uniform(-0.3, 0.3, 2),
            0.05,
            1.0,
            0.8,
            0.05,
            2.0,
            1.5,
        )
        s = sampling_allowance(dt, L, f_bar + np.sqrt(2) * u_max)
        k_star = hold_steps(
            np.linalg.norm(X - centers, axis=1),
            radii,
            0.0,
            0.0,
            e0,
            s,
            L,
            f_bar,
            phi,
            u_max,
            gamma,
            dt,
            2000,
        )
        G = Lin = 0.0
        for k in range(k_star + 1):
            G1, L1 = predictor_bound_step(G, Lin, e0, s, L, f_bar, np.linalg.norm(phi), dt)
            A, b, h_bar = loss_rows(
                X,
                centers,
                radii,
                min(G, Lin),
                min(G1, L1),
                phi,
                np.linalg.norm(phi) + np.sqrt(2) * u_max,
                gamma,
                dt,
            )
            holds = np.all(A @ (-phi) >= b) and np.all(h_bar >= 0)
            assert holds == (k < k_star), (k, k_star)
            G, Lin = G1, L1


# ------------------------------------------------------------------------------- scenario


def random_config(seed: int, **overrides) -> AdaptiveDNNConfig:
    """A random layout of 1-4 obstacles with a random drift within 0.6 u_max."""
    rng = np.random.default_rng(seed)
    while True:
        u_max = float(rng.uniform(1.0, 2.0))
        params = {
            "start": random_point(rng, (-5, -3.5), (-2.5, 2.5)),
            "goal": random_point(rng, (3.5, 5), (-2.5, 2.5)),
            "obstacles": random_obstacles(rng, (1, 4), (-3, 3), (-2.5, 2.5), (0.2, 0.9)),
            "r_safe": float(rng.uniform(0.0, 0.4)),
            "u_max": u_max,
            "gamma": float(rng.uniform(0.5, 5.0)),
            "drift": str(rng.choice(["vortex", "river", "bumps", "teacher"])),
            "drift_speed": float(rng.uniform(0.2, 0.6) * u_max),
            "drift_scale": float(rng.uniform(0.6, 2.0)),
            "drift_angle": float(rng.uniform(-180, 180)),
            "drift_center": random_point(rng, (-3, 3), (-2, 2)),
            "drift_seed": seed,
            "seed": seed,
            "gain0": float(rng.uniform(0.1, 5.0)),
            "k_theta": float(rng.uniform(0.0, 0.01)),
            "loss": (),
        }
        params.update(overrides)
        try:
            return AdaptiveDNNConfig(**params)
        except InvalidParameterError:  # start inside an obstacle: draw again
            continue


def run(config: AdaptiveDNNConfig, steps: int = 200):
    robot = AdaptiveDNNScenario(config)
    traj = simulate(robot, steps=steps)
    return robot, traj, robot.metrics(traj)


@pytest.mark.parametrize("block", range(5))
def test_adaptive_filter_never_violates_over_100_random_layouts_and_drifts(block):
    for seed in range(20 * block, 20 * block + 20):
        config = random_config(seed)
        _, traj, metrics = run(config, steps=180)
        assert metrics["violations"] == 0, (seed, metrics["min_h"])
        assert metrics["estimator_bound_violations"] == 0, seed  # the bound the filter used
        assert np.all(np.abs(traj.u) <= config.u_max + 1e-12)


@pytest.mark.parametrize("block", range(3))
def test_loss_windows_within_the_guaranteed_one_give_zero_violations(block):
    """Lose feedback at a random time; then rerun with the loss cut to the guaranteed window.

    Where the state at the loss start allows no certificate (next to an obstacle, or a
    model outside the input box) the guaranteed window is 0 and there is nothing to check;
    most random cases allow one.
    """
    certified = 0
    for seed in range(100 + 6 * block, 106 + 6 * block):
        rng = np.random.default_rng(seed)
        start = float(np.round(rng.uniform(2.0, 6.0), 2))
        long = random_config(seed, loss=((start, start + 6.0),))
        _, _, first = run(long, steps=220)
        guaranteed = first["loss_windows"][0]["guaranteed"]
        if guaranteed == 0.0:
            continue
        certified += 1
        config = dataclasses.replace(long, loss=((start, start + guaranteed),))
        _, traj, metrics = run(config, steps=220)
        assert metrics["loss_windows"][0]["guaranteed"] == guaranteed
        assert metrics["loss_steps"] == round(guaranteed / config.dt)
        assert metrics["violations"] == 0 and metrics["violations_during_loss"] == 0, seed
        assert metrics["predictor_bound_violations"] == 0, seed
        lost = traj.extras["lost"].astype(bool)
        assert not np.any(traj.status[lost] == SafetyStatus.INFEASIBLE), seed
    assert certified >= 3


def test_default_run_compares_the_three_filters():
    """The default layout is the designed case: the river pushes into the lower obstacle."""
    results = {
        kind: run(AdaptiveDNNConfig(filter=kind), steps=300)[2]
        for kind in ("no-model", "adaptive", "oracle")
    }
    assert results["no-model"]["violations"] > 0
    assert results["adaptive"]["violations"] == results["oracle"]["violations"] == 0
    assert results["adaptive"]["reached_goal"] and results["oracle"]["reached_goal"]
    assert results["adaptive"]["violations_during_loss"] == 0


def test_realisable_drift_error_falls_at_least_tenfold():
    _, traj, metrics = run(AdaptiveDNNConfig(drift="teacher", drift_speed=2.0, loss=()), 300)
    err = traj.extras["approx_error"]
    assert err[-60:].mean() < 0.1 * err[:10].mean()
    assert metrics["final_rms_error"] < 0.3 * traj.extras["rms_error"][0]  # also off the path
    param = traj.extras["param_error"]
    assert np.all(np.isfinite(param)) and param[-1] > 0.5 * param[0]  # theta* not identified


def test_gamma_and_theta_stay_bounded_over_a_long_run_with_goal_changes():
    robot = AdaptiveDNNScenario(AdaptiveDNNConfig(kappa0=50.0, theta_max=12.0, loss=()))
    goals = [(4.5, 0.0), (-4.5, 2.0), (4.0, -2.5), (-4.5, -2.0)]
    for goal in goals:
        robot.set_goal(goal)
        for _ in range(200):
            robot.step()
    G = robot.adaptation.Gamma.numpy()
    eig = np.linalg.eigvalsh(G)
    assert np.abs(G - G.T).max() <= 1e-13 * np.abs(G).max() and eig[0] > 0
    assert eig[-1] <= robot.adaptation.gamma_bound * (1 + 1e-9)
    assert robot.adaptation.gamma_bound <= 50.0 * (1 + 1e-12)
    assert float(torch.linalg.vector_norm(robot.net.theta)) <= 12.0 * (1 + 1e-12)


def test_same_seed_same_numbers():
    a = run(random_config(3, loss=((3.0, 4.0),)), 150)
    b = run(random_config(3, loss=((3.0, 4.0),)), 150)
    np.testing.assert_array_equal(a[1].x, b[1].x)
    np.testing.assert_array_equal(a[1].extras["phi"], b[1].extras["phi"])
    assert json.dumps(a[2]) == json.dumps(b[2])


def test_toggling_the_drift_and_feedback_while_running():
    robot = AdaptiveDNNScenario(AdaptiveDNNConfig(loss=()))
    for _ in range(20):
        robot.step()
    assert robot.toggle_disturbance("vortex") and robot.config.drift == "vortex"
    assert not robot.toggle_disturbance("vortex") and robot.config.drift == "off"
    assert robot.toggle_feedback()
    record = robot.step()
    assert record.extras["lost"] and robot.loss is not None
    assert not robot.toggle_feedback()
    assert not robot.step().extras["lost"] and robot.loss is None


def test_rebuild_changes_the_network_and_keeps_the_state():
    robot = AdaptiveDNNScenario(AdaptiveDNNConfig(loss=()))
    for _ in range(10):
        robot.step()
    x = robot.x.copy()
    robot.set_params(hidden=8, blocks=2)
    assert robot.net.n_params == NetworkShape(2, 2, 8, 2).n_params
    np.testing.assert_array_equal(robot.x, x)
    assert robot.adaptation.gamma_bound == robot.config.gain0


# ------------------------------------------------------------------------------- CLI, window


def test_json_has_the_issue_fields_and_is_strict(capsys):
    assert main(["run", "adaptive-dnn", "--json", "--steps", "120", "--set", "loss=2,3"]) == 0
    out = capsys.readouterr().out
    report = json.loads(out)
    fields = {
        "final_approximation_error",
        "max_theta_norm",
        "max_gamma_norm",
        "loss_steps",
        "violations_during_loss",
        "guaranteed_loss_window",
        "filter",
        "min_h",
        "violations",
        "time_to_goal",
    }
    assert fields <= report.keys()
    json.dumps(report, allow_nan=False)  # no NaN or Infinity
    assert report["loss_steps"] == 20 and report["params"]["loss"] == [[2.0, 3.0]]


def test_every_key_of_the_issue_is_settable():
    config = apply_overrides(
        AdaptiveDNNConfig(),
        [
            "gamma=1.5",
            "hidden=8",
            "blocks=2",
            "drift=off",
            "loss=4,5.5;9,9.5",
            "start=-4,1",
            "goal=4,-1",
            "obstacles=0,0,1",
            "dt=0.02",
            "seed=3",
            "gain0=2",
            "k_theta=0.002",
            "beta0=1",
            "kappa0=200",
            "theta_max=20",
            "k_x=15",
            "k_f=25",
            "filter=oracle",
        ],
    )
    assert config.loss == ((4.0, 5.5), (9.0, 9.5)) and config.drift == "off"
    assert (config.hidden, config.blocks, config.filter) == (8, 2, "oracle")
    assert apply_overrides(config, ["loss=off"]).loss == ()
    again = apply_overrides(AdaptiveDNNConfig(), [f"loss={'4,5.5;9,9.5'}"])
    assert config_to_dict(again)["loss"] == [[4.0, 5.5], [9.0, 9.5]]


@pytest.mark.parametrize(
    ("pair", "needle"),
    [
        ("hidden=0", "hidden"),
        ("blocks=-1", "blocks"),
        ("gain0=-1", "gain0"),
        ("k_theta=-0.1", "k_theta"),
        ("k_x=-2", "k_x"),
        ("kappa0=0", "kappa0"),
        ("kappa0=0.5", "kappa0"),
        ("loss=5,4", "loss"),
        ("loss=1,3;2,4", "overlaps"),
        ("loss=abc", "loss"),
        ("gamma=50", "gamma * dt"),
        ("drift=magic", "drift"),
        ("k_x=500", "estimator step"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, pair, needle):
    assert main(["run", "adaptive-dnn", "--set", pair]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1


def test_run_demo_matches_the_scenario():
    report = run_demo("adaptive-dnn", ["loss=off"], steps=60)
    traj = report.pop("_trajectory")
    assert len(traj) == 61 and report["loss_steps"] == 0


def test_window_buttons_readouts_and_overlay():
    with open_window("adaptive-dnn", dpi=50) as window:
        window.advance(3)
        text = window.readout_text()
        assert "CBF status" in text and "DNN parameters" in text and "p = 354" in text
        assert "(if lost now)" in window.readout_text()
        window.press("cut feedback", window.scenario.window_buttons()["cut feedback"])
        assert window.buttons["cut feedback"].label.get_text() == "restore feedback"
        window.advance(2)
        assert window.scenario.loss is not None
        text = window.readout_text()
        assert "lost since" in text and "(this loss)" in text
        assert f"{window.scenario.loss.guaranteed:.2f} s (this loss)" in text
        assert window.overlay._predicted.get_visible()
        buttons = window.scenario.window_buttons()
        assert buttons["width 16"]() == "width 32"
        assert buttons["blocks 1"]() == "blocks 2"
        buttons["Rebuild"]()
        assert (window.scenario.config.hidden, window.scenario.config.blocks) == (32, 2)
        assert window.scenario.net.n_params == NetworkShape(2, 2, 32, 2).n_params
        window.toggle("vortex")
        assert window.buttons["vortex"].label.get_text() == "vortex: on"
        assert window.buttons["river"].label.get_text() == "river: off"
        window.sliders["gain0"].set_val(5.0)
        assert window.scenario.adaptation.gamma_bound == 5.0


def test_window_refuses_to_rebuild_a_network_too_large_to_step_live():
    with open_window("adaptive-dnn", dpi=50) as window:
        buttons = window.scenario.window_buttons()
        assert [buttons["width 16"](), buttons["width 16"]()] == ["width 32", "width 64"]
        assert [buttons["blocks 1"](), buttons["blocks 1"]()] == ["blocks 2", "blocks 3"]
        window.press("Rebuild", buttons["Rebuild"])  # 64 x 3: p = 12,802
        assert window.scenario.net.n_params == 354 and window.scenario.config.hidden == 16
        label = window.message.get_text().replace("\n", " ")
        assert "p = 12,802 > 5,000" in label and "--set hidden=64 --set blocks=3" in label
        buttons["blocks 1"]()  # 64 x 0 builds
        window.press("Rebuild", buttons["Rebuild"])
        assert window.scenario.net.n_params == NetworkShape(2, 2, 64, 0).n_params
        window.advance(2)
        assert np.all(np.isfinite(window.scenario.x))


# ------------------------------------------------------------------------------- cruise control


def test_cruise_control_preset_learns_the_resistance_and_keeps_the_headway():
    from cbfdocs.scenarios.adaptive_cruise import AdaptiveCruise, AdaptiveCruiseConfig

    config = AdaptiveCruiseConfig()
    assert (config.mass, config.f0, config.f1, config.f2) == (1650.0, 0.1, 5.0, 0.25)
    assert (config.v_lead, config.v_desired, config.headway) == (14.0, 24.0, 1.8)
    for kind in ("no-model", "adaptive", "oracle"):
        car = AdaptiveCruise(AdaptiveCruiseConfig(filter=kind))
        traj = simulate(car, 500)
        m = car.metrics(traj)
        assert m["violations"] == 0 and m["infeasible_steps"] == 0, kind
        assert m["max_speed"] <= config.v_max and m["min_time_headway"] >= 1.8 - 1e-6
        assert m["estimator_bound_violations"] == 0
        assert np.all(np.abs(traj.u) <= config.u_bound * (1 + 1e-12))
        if kind == "adaptive":
            assert m["final_approximation_error"] < 0.01 * m["initial_approximation_error"]
            assert abs(m["final_speed"] - config.v_lead) < 0.05  # settled behind the lead car


def test_changes_during_a_loss_end_its_certificate_and_keep_the_bounds_valid():
    robot = AdaptiveDNNScenario(AdaptiveDNNConfig(loss=((3.0, 4.5),)))
    records = [robot.step() for _ in range(65)]  # into the loss
    assert robot.loss is not None
    robot.set_params(drift="vortex")
    loss = robot.loss
    assert loss.certified == 0
    assert loss.e0 == pytest.approx(robot.drift.bound + np.linalg.norm(loss.phi0))
    robot.set_params(hidden=8)  # rebuilt while no measurement arrives
    assert robot.loss is loss and robot.net.n_params == NetworkShape(2, 2, 8, 1).n_params
    np.testing.assert_allclose(loss.phi0, robot.net.value(loss.x0))
    records += [robot.step() for _ in range(80)]
    traj = simulate(robot, 1, reset=False)
    assert np.all(np.isfinite(traj.x))
    est = [
        r.extras["estimation_error"] <= r.extras["z_bar"] * (1 + 1e-9) + 1e-12
        for r in records
        if not r.extras["lost"]
    ]
    assert all(est)
    lost = [r for r in records if r.extras["lost"]]
    assert all(np.linalg.norm(r.x - r.extras["x_pred"]) <= r.extras["x_bar"] + 1e-12 for r in lost)


def test_a_scheduled_loss_shows_as_lost_in_the_window_with_its_own_window():
    with open_window("adaptive-dnn", dpi=50) as window:  # the default loss: 9 s to 10 s
        window.advance(round(9.2 / window.scenario.dt))
        text = window.readout_text()
        assert "lost since 9.00 s" in text and "(this loss)" in text
        assert window.buttons["cut feedback"].label.get_text() == "cut feedback"

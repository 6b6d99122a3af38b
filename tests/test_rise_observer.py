"""Demo 3: the RISE observer, bounded disturbances, the robust filters and the stated bound."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from layouts import random_obstacles, random_point
from windows import open_window

from cbfdocs.disturbances import ConstantWind, DisturbanceField, SinusoidalGust, Vortex, saturate
from cbfdocs.errors import CbfdocsError, InvalidParameterError, UnknownNameError
from cbfdocs.observers import (
    RiseGains,
    RiseObserver,
    decay_rate,
    direction,
    disturbance_margin,
    error_bound,
    robust_cbf_constraints,
    sampling_residual,
)
from cbfdocs.params import apply_overrides, changed_settings, config_to_dict, schedule_state
from cbfdocs.scenarios import DemoSpec, SliderSpec
from cbfdocs.scenarios.rise_observer import (
    DISTURBANCE_NAMES,
    RiseObserverConfig,
    RiseObserverScenario,
    simulate_with_switches,
)
from cbfdocs.sim import simulate
from cbfdocs.status import SafetyStatus
from cbfdocs.viz.fields import DisturbanceOverlay
from cbfdocs.viz.scene import Scene

# One obstacle straight between start and goal, wind blowing the robot into it: the robot
# presses against the obstacle, so only the disturbance margin decides whether it stays out.
PRESS = {
    "start": (-3.0, 0.0),
    "goal": (3.0, 0.0),
    "obstacles": ((0.0, 0.0, 1.0),),
    "wind_angle": 0.0,
}


def random_config(seed: int, **overrides) -> RiseObserverConfig:
    """A random layout of 1-5 obstacles with random wind, gust and vortex, all within d_bar.

    The observer gain beta is chosen above the disturbance's rate bound, at least 1: the
    pages' working rule beta >= sup |d'|. The theorem behind the stated bound also assumes a
    bound on |d''|, which is not checked here; the tests measure whether the bound holds.
    """
    rng = np.random.default_rng(seed)
    while True:
        u_max = float(rng.uniform(1.0, 2.0))
        params = {
            "start": random_point(rng, (-5, -3.5), (-2.5, 2.5)),
            "goal": random_point(rng, (3.5, 5), (-2.5, 2.5)),
            "obstacles": random_obstacles(rng, (1, 5), (-3, 3), (-2.5, 2.5), (0.2, 0.9)),
            "r_safe": float(rng.uniform(0.0, 0.4)),
            "u_max": u_max,
            "gamma": float(rng.uniform(0.5, 5.0)),
            "d_bar": (d_bar := float(rng.uniform(0.2, 0.7) * u_max)),
            "d_max": d_bar,  # the filter's bound is right about the true disturbance
            "wind": bool(rng.random() < 0.8),
            "wind_speed": float(rng.uniform(0.0, 1.2)),  # may exceed d_max: then saturated
            "wind_angle": float(rng.uniform(-180, 180)),
            "gust": bool(rng.random() < 0.5),
            "gust_amplitude": float(rng.uniform(0.0, 0.8)),
            "gust_period": float(rng.uniform(2.0, 8.0)),
            "gust_angle": float(rng.uniform(-180, 180)),
            "vortex": bool(rng.random() < 0.5),
            "vortex_strength": float(rng.uniform(-0.8, 0.8)),
            "vortex_center": random_point(rng, (-3, 3), (-2, 2)),
            "vortex_radius": float(rng.uniform(0.5, 2.5)),
            "seed": seed,
        }
        params.update(overrides)
        try:
            config = RiseObserverConfig(**params)
        except InvalidParameterError:  # start inside an obstacle: draw again
            continue
        if "beta" in overrides:
            return config
        rate = config.make_disturbance().rate_bound(config.speed_bound())
        return dataclasses.replace(config, beta=max(1.0, rate))


def run(config: RiseObserverConfig, steps: int = 300):
    robot = RiseObserverScenario(config)
    traj = simulate(robot, steps=steps)
    return robot, traj, robot.metrics(traj)


# ------------------------------------------------------------------------------ observer


@settings(max_examples=20, deadline=None)
@given(
    st.floats(-0.8, 0.8),
    st.floats(-0.8, 0.8),
    st.floats(1.5, 6.0),
    st.floats(0.5, 5.0),
)
def test_constant_disturbance_estimate_converges(dx, dy, alpha, k_d):
    """To the stated bound plus the sampling allowance's residual term, never worse."""
    d, h, x, beta, t_end = np.array([dx, dy]), 2.5e-3, np.zeros(2), 0.5, 20.0
    u = np.array([0.7, -0.3])  # the input cancels in the error dynamics
    observer = RiseObserver(RiseGains(alpha, k_d, beta), x)
    for _ in range(round(t_end / h)):
        observer.update(x, u, h)
        x = x + h * (u + d)
    gains = observer.gains
    tolerance = 2 * sampling_residual(alpha, k_d, beta, h)
    tolerance += error_bound(t_end, float(np.linalg.norm(d)), gains.decay_rate)
    assert np.linalg.norm(observer.estimate(x) - d) <= tolerance


def test_constant_wind_estimate_converges_in_the_scenario():
    _, traj, metrics = run(RiseObserverConfig(wind_speed=0.6, wind_angle=30.0), steps=300)
    assert metrics["final_estimation_error"] < 0.05
    assert metrics["settling_time"] is not None and metrics["settling_time"] < 3.0
    np.testing.assert_allclose(
        traj.extras["d_hat"][-50:].mean(axis=0), traj.extras["d"][-1], atol=0.02
    )


@pytest.mark.parametrize(
    ("alpha", "k_d", "beta", "h"),
    [
        (3.0, 2.0, 1.0, 2.5e-3),
        (3.0, 2.0, 2.0, 6e-4),
        (30.0, 2.0, 0.5, 2.5e-3),
        (10.0, 10.0, 2.0, 1e-3),
    ],
)
def test_sampled_sign_term_leaves_the_measured_residual(alpha, k_d, beta, h):
    """After convergence the Euler-stepped observer circles at beta sqrt(h / (alpha + k_d))."""
    d, x, u = np.array([0.3, -0.4]), np.zeros(2), np.zeros(2)
    observer = RiseObserver(RiseGains(alpha, k_d, beta), x)
    late = []
    steps = round(20.0 / h)
    for j in range(steps):
        observer.update(x, u, h)
        x = x + h * (u + d)
        if j > 0.75 * steps:
            late.append(np.linalg.norm(observer.estimate(x) - d))
    assert max(late) == pytest.approx(sampling_residual(alpha, k_d, beta, h), rel=0.05)


@pytest.mark.parametrize("angle", [0.0, 45.0, 90.0, 30.0])
def test_residual_stays_below_twice_the_law_in_every_direction(angle):
    """Along a symmetry axis the error oscillates on a line (peaks ~1.85x the law) instead
    of circling: the filter's allowance takes twice the law."""
    d = 0.5 * np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle))])
    h, x, u = 2.5e-3, np.zeros(2), np.zeros(2)
    observer = RiseObserver(RiseGains(3.0, 2.0, 1.0), x)
    late = []
    for j in range(8000):
        observer.update(x, u, h)
        x = x + h * (u + d)
        if j > 6000:
            late.append(np.linalg.norm(observer.estimate(x) - d))
    law = sampling_residual(3.0, 2.0, 1.0, h)
    assert law <= max(late) < 2.0 * law


def test_residual_error_in_the_scenario_shrinks_with_the_observer_step():
    late = {}
    for n_sub in (5, 80):
        _, _, metrics = run(RiseObserverConfig(n_sub=n_sub, wind_angle=30.0), steps=300)
        late[n_sub] = metrics["late_estimation_error"]
    assert late[80] < 0.5 * late[5]  # ~ sqrt(h): a factor 4 for 16 times smaller steps


def test_direction_is_defined_at_zero():
    np.testing.assert_array_equal(direction(np.zeros(2)), [0.0, 0.0])
    np.testing.assert_allclose(direction(np.array([3.0, -4.0])), [0.6, -0.8])


def test_decay_rate_and_bound():
    assert decay_rate(3.0, 2.0) == 1.0
    assert decay_rate(1.5, 4.0) == 0.25
    assert RiseGains(5.0, 0.6, 1.0).decay_rate == pytest.approx(0.3)
    np.testing.assert_allclose(error_bound([0.0, 1.0], 0.5, 2.0), [1.0, math.exp(-2.0)])


def test_gain_change_keeps_the_estimate_continuous():
    robot = RiseObserverScenario()
    for _ in range(20):
        robot.step()
    before = robot.observer.estimate(robot.x)
    robot.set_params(k_d=7.0, alpha=5.0, beta=0.3)
    np.testing.assert_allclose(robot.observer.estimate(robot.x), before, atol=1e-12)
    assert robot.observer.gains == RiseGains(5.0, 7.0, 0.3)
    assert robot.observer.error_bound(robot.config.d_bar) == pytest.approx(2 * 0.8)


# --------------------------------------------------------------------------- disturbances


@settings(max_examples=60, deadline=None)
@given(
    wind=st.tuples(st.booleans(), st.floats(0, 3), st.floats(-360, 360)),
    gust=st.tuples(st.booleans(), st.floats(0, 3), st.floats(0.1, 10), st.floats(-360, 360)),
    vortex=st.tuples(st.booleans(), st.floats(-3, 3), st.floats(0.1, 4)),
    # 0, or at least 1e-100: below that the squares inside any norm underflow to subnormals
    d_bar=st.one_of(st.just(0.0), st.floats(1e-100, 2)),
    t=st.floats(0, 100),
    seed=st.integers(0, 1000),
)
def test_disturbance_never_exceeds_its_size_limit(wind, gust, vortex, d_bar, t, seed):
    config = RiseObserverConfig(
        wind=wind[0],
        wind_speed=wind[1],
        wind_angle=wind[2],
        gust=gust[0],
        gust_amplitude=gust[1],
        gust_period=gust[2],
        gust_angle=gust[3],
        vortex=vortex[0],
        vortex_strength=vortex[1],
        vortex_radius=vortex[2],
        d_max=d_bar,
    )
    field = config.make_disturbance()
    points = np.random.default_rng(seed).uniform(-8, 8, size=(200, 2))
    points[0] = config.vortex_center  # the vortex centre, where the field is smooth and zero
    norms = np.linalg.norm(field.value(points, t), axis=1)
    assert np.all(norms <= d_bar * (1 + 1e-12))
    for component in field.components.values():  # each alone stays within its amplitude
        own = np.linalg.norm(component.value(points, t), axis=1)
        assert np.all(own <= abs(component.max_norm) * (1 + 1e-12))


def test_components_have_the_documented_form():
    x = np.array([[1.0, 2.0], [-3.0, 0.5]])
    np.testing.assert_allclose(
        ConstantWind(0.5, 90.0).value(x, 3.0), [[0, 0.5], [0, 0.5]], atol=1e-15
    )
    gust = SinusoidalGust(0.4, 4.0, 0.0)
    np.testing.assert_allclose(gust.value(x, 1.0), [[0.4, 0.0], [0.4, 0.0]], atol=1e-15)
    vortex = Vortex(0.5, (1.0, 1.0), 2.0)
    on_core = np.array([3.0, 1.0])  # distance = core radius: peak speed, counter-clockwise
    np.testing.assert_allclose(vortex.value(on_core, 0.0), [0.0, 0.5])
    np.testing.assert_allclose(vortex.value(np.array([1.0, 1.0]), 0.0), [0.0, 0.0])
    np.testing.assert_allclose(saturate(np.array([3.0, 4.0]), 1.0), [0.6, 0.8])


def test_toggling_a_disturbance_while_running():
    robot = RiseObserverScenario()
    assert robot.disturbance_names == DISTURBANCE_NAMES
    assert robot.disturbance_enabled("wind") and not robot.disturbance_enabled("gust")
    for _ in range(40):
        robot.step()
    assert robot.toggle_disturbance("gust") is True
    assert robot.toggle_disturbance("wind") is False
    assert robot.config.gust and not robot.config.wind
    assert robot.observer.t_restart == pytest.approx(robot.t)  # the bound restarts
    record = robot.step()
    np.testing.assert_array_equal(record.extras["enabled"], [0.0, 1.0, 0.0])
    with pytest.raises(UnknownNameError, match="breeze"):
        robot.disturbance.with_enabled("breeze", True)


def test_switches_happen_at_their_time():
    robot = RiseObserverScenario()
    traj = simulate_with_switches(robot, 200, {5.0: ("vortex",), 7.5: ("wind", "gust")})
    on = traj.extras["enabled"]
    k5, k75 = int(np.searchsorted(traj.t, 5.0 - 1e-9)), int(np.searchsorted(traj.t, 7.5 - 1e-9))
    np.testing.assert_array_equal(on[k5 - 1], [1, 0, 0])
    np.testing.assert_array_equal(on[k5], [1, 0, 1])
    np.testing.assert_array_equal(on[k75], [0, 1, 1])
    assert traj.extras["bound"][k5] == pytest.approx(2 * robot.config.d_bar)


# --------------------------------------------------------------------- margins and rows


@settings(max_examples=200, deadline=None)
@given(
    grad=st.lists(st.floats(-5, 5), min_size=6, max_size=6),
    d=st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
    err=st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
    d_bar=st.floats(0, 2),
    slack=st.floats(0, 1),
)
def test_margin_bounds_the_disturbance_term(grad, d, err, d_bar, slack):
    grad_B = np.array(grad).reshape(3, 2)
    d = saturate(np.array(d), d_bar)
    d_hat = d - np.array(err)
    ub = float(np.linalg.norm(err)) + slack  # a true bound on the estimation error
    worst = disturbance_margin(grad_B, d_hat, d_bar, ub, "worst-case")
    observer = disturbance_margin(grad_B, d_hat, d_bar, ub, "observer")
    truth = grad_B @ d
    tol = 1e-12 * (1 + np.abs(truth))
    assert np.all(worst >= truth - tol) and np.all(observer >= truth - tol)
    assert np.all(observer <= worst)  # never more conservative than the worst case
    np.testing.assert_array_equal(disturbance_margin(grad_B, d_hat, d_bar, ub, "unaware"), 0.0)


def test_rows_are_the_robust_constraint():
    B = np.array([-0.5, 0.2])
    grad_B = np.array([[1.0, 2.0], [-3.0, 0.5]])
    chi = np.array([0.3, -0.1])
    A, b = robust_cbf_constraints(B, grad_B, chi, gamma=2.0)
    u = np.array([-0.2, 0.4])
    # A u >= b  <=>  grad_B u <= -gamma B - chi
    np.testing.assert_allclose(A @ u - b, -(grad_B @ u) - 2.0 * B - chi)
    _, b_seed = robust_cbf_constraints(B, grad_B, chi, gamma=2.0, form="max-zero")
    np.testing.assert_allclose(b_seed, [0.3, 2.0 * 0.2 - 0.1])
    with pytest.raises(InvalidParameterError, match="gamma_form"):
        robust_cbf_constraints(B, grad_B, chi, 2.0, form="linear")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="filter"):
        disturbance_margin(grad_B, np.zeros(2), 1.0, 1.0, kind="best")  # type: ignore[arg-type]


# ------------------------------------------------------------------------------- safety


@pytest.mark.parametrize("block", range(5))
def test_observer_filter_never_violates_over_100_random_layouts(block):
    for seed in range(20 * block, 20 * block + 20):
        config = random_config(seed)
        _, traj, metrics = run(config, steps=260)
        assert metrics["violations"] == 0, (seed, metrics["min_h"])
        assert metrics["filter_bound_violations"] == 0, seed  # the bound the filter used held
        assert np.all(np.abs(traj.u) <= config.u_max + 1e-12)  # box inside the QP
        assert np.all(np.linalg.norm(traj.extras["d"], axis=1) <= config.d_bar * (1 + 1e-12))


def test_worst_case_filter_never_violates():
    """Exact in discrete time: the substep sum of d has norm <= d_bar dt."""
    for seed in range(100, 110):
        _, _, metrics = run(random_config(seed, filter="worst-case"), steps=260)
        assert metrics["violations"] == 0, seed


def test_unaware_filter_violates_where_the_others_do_not():
    results = {
        f: run(RiseObserverConfig(**PRESS, filter=f))[2]
        for f in ("unaware", "worst-case", "observer")
    }
    assert results["unaware"]["violations"] > 0
    assert results["unaware"]["min_h"] < -0.01
    assert results["worst-case"]["violations"] == 0
    assert results["observer"]["violations"] == 0
    # less conservative: it gets closer to the obstacle than the worst-case filter
    assert results["observer"]["min_h"] < results["worst-case"]["min_h"]


def test_default_run_compares_the_three_filters():
    out = {
        f: run(RiseObserverConfig(filter=f), steps=400)[2]
        for f in ("unaware", "worst-case", "observer")
    }
    assert out["unaware"]["violations"] > 0
    assert out["worst-case"]["violations"] == out["observer"]["violations"] == 0
    assert out["observer"]["time_to_goal"] < out["worst-case"]["time_to_goal"]
    assert out["observer"]["mean_modification"] < out["worst-case"]["mean_modification"]


def test_the_seeds_bare_bound_is_not_enough_in_sampled_time():
    """With ub_floor = 0 the filter trusts 2 d_bar exp(-lambda t) alone, which the sampled
    estimate soon exceeds: pressing against an obstacle, the robot then slips into the margin."""
    _, _, metrics = run(RiseObserverConfig(**PRESS, ub_floor=0.0), steps=300)
    assert metrics["filter_bound_violations"] > 0
    assert metrics["violations"] > 0
    _, _, safe = run(RiseObserverConfig(**PRESS), steps=300)  # automatic allowance
    assert safe["filter_bound_violations"] == 0 and safe["violations"] == 0


@pytest.mark.parametrize(("beta", "safe"), [(0.5, False), (1.0, False), (2.5, True)])
def test_safety_needs_beta_above_the_disturbance_rate(beta, safe):
    """A fast gust (|d'| <= 2 pi a / T, asserted below) into the obstacle: with beta below
    that rate bound (the working rule fails) the estimate lags, and the observer-aided filter
    trusts a wrong estimate; with beta above it the run is measured safe."""
    gust = {"gust": True, "gust_angle": 0.0, "gust_amplitude": 0.4, "gust_period": 1.5}
    config = RiseObserverConfig(**PRESS, wind_speed=0.3, beta=beta, **gust)
    _, _, metrics = run(config, steps=300)
    assert metrics["rate_bound"] == pytest.approx(2 * math.pi * 0.4 / 1.5)
    assert metrics["beta_dominates_rate"] is safe
    assert (metrics["violations"] == 0) is safe
    assert (metrics["filter_bound_violations"] == 0) is safe


def test_max_zero_gamma_form_forbids_any_approach():
    """gamma_i = gamma max{B_i, 0} is zero on the safe set: no barrier may ever decrease."""
    calm = {"wind": False, "filter": "unaware"}
    _, traj, metrics = run(RiseObserverConfig(**calm, gamma_form="max-zero"), steps=300)
    assert np.all(np.diff(traj.h, axis=0) >= -1e-12)  # h_i = -B_i never decreases
    assert not metrics["reached_goal"]
    _, _, class_k = run(RiseObserverConfig(**calm), steps=400)
    assert class_k["reached_goal"] and class_k["violations"] == 0


def test_dragging_the_robot_into_an_obstacle_is_reported_not_raised():
    robot = RiseObserverScenario()
    for _ in range(10):
        robot.step()
    d_hat = robot.observer.estimate(robot.x)
    robot.set_position(robot.obstacles.centers[0] + [0.1, 0.0])
    np.testing.assert_allclose(robot.observer.estimate(robot.x), d_hat, atol=1e-12)
    assert robot.step().status in (SafetyStatus.VIOLATED, SafetyStatus.INFEASIBLE)


# --------------------------------------------------------------------- the stated bound


def test_stated_bound_holds_in_the_transient_and_fails_at_the_sampling_floor():
    """Measured, not assumed: the error stays below 2 d_bar exp(-lambda t) while that bound is
    above ~0.1 m/s, then the bound decays below the error floor of the sampled observer."""
    for extra in ({}, {"gust": True}, {"gust": True, "vortex": True}):
        config = RiseObserverConfig(**extra)
        _, traj, metrics = run(config, steps=400)
        err, bound = traj.extras["d_tilde"], traj.extras["bound"]
        assert not np.any((err > bound) & (bound > 0.1)), extra
        assert metrics["filter_bound_violations"] == 0, extra  # bound + ub_floor holds
        assert metrics["bound_violations"] > 0, extra  # ... the bare bound does not
        t_floor = math.log(2 * config.d_bar / 0.1) / metrics["decay_rate"]
        assert metrics["first_bound_violation"] > t_floor, extra


def test_stated_bound_fails_when_beta_is_below_the_disturbance_rate():
    """With beta far below the gust's rate bound 2 pi a / T (the working rule beta >= sup |d'|
    fails), the error never settles and the filter's bound fails."""
    _, _, metrics = run(RiseObserverConfig(gust=True, beta=0.05), steps=400)
    assert metrics["settling_time"] is None
    assert metrics["late_estimation_error"] > 0.1
    assert metrics["filter_bound_violations"] > 0


def test_bound_from_time_zero_fails_at_a_switch_the_restarted_one_holds_there():
    robot = RiseObserverScenario()
    traj = simulate_with_switches(robot, 200, {5.0: ("vortex",)})
    err, t = traj.extras["d_tilde"], traj.t
    after = (t >= 5.0) & (t < 6.0)
    from_zero = error_bound(t, robot.config.d_bar, robot.config.gains().decay_rate)
    assert np.any(err[after] > from_zero[after])
    assert np.all(err[after] <= traj.extras["bound"][after])


# --------------------------------------------------------------------- inputs, interface


@pytest.mark.parametrize(
    ("overrides", "name", "needle"),
    [
        ({"alpha": 1.0}, "alpha", r"must be in \(1, inf\)"),
        ({"alpha": 0.5}, "alpha", "alpha=0.5"),
        ({"alpha": -2.0}, "alpha", "alpha=-2.0"),
        ({"k_d": 0.0}, "k_d", "must be > 0"),
        ({"k_d": -1.0}, "k_d", "k_d=-1.0"),
        ({"beta": -0.1}, "beta", "beta=-0.1"),
        ({"beta": 0.0}, "beta", "must be > 0"),
        ({"d_bar": -0.1}, "d_bar", "must be >= 0"),
        ({"gamma": -1.0}, "gamma", "must be > 0"),
        ({"ub_floor": -0.01}, "ub_floor", ">= 0"),
        ({"u_max": 0.0}, "u_max", "> 0"),
        ({"rho": 0.0}, "rho", "> 0"),
        ({"dt": 0.0}, "dt", r"\(0, 1\]"),
        ({"dt": float("nan")}, "dt", "dt"),
        ({"n_sub": 0}, "n_sub", r"\[1, 1000\]"),
        ({"n_sub": 2.5}, "n_sub", "integer"),
        ({"seed": -1}, "seed", "integer"),
        ({"noise": -1.0}, "noise", ">= 0"),
        ({"wind_speed": -0.5}, "wind_speed", ">= 0"),
        ({"gust_amplitude": -0.5}, "gust_amplitude", ">= 0"),
        ({"gust_period": 0.0}, "gust_period", "> 0"),
        ({"vortex_radius": 0.0}, "vortex_radius", "> 0"),
        ({"vortex_center": (0.0, float("inf"))}, "vortex_center", "finite"),
        ({"vortex_strength": float("nan")}, "vortex_strength", "finite"),
        ({"filter": "robust"}, "filter", "'unaware', 'worst-case', 'observer'"),
        ({"gamma_form": "linear"}, "gamma_form", "'class-k', 'max-zero'"),
        ({"start": (-2.2, -0.55)}, "start", "inside obstacle 0"),
    ],
)
def test_bad_input_names_the_parameter_and_range(overrides, name, needle):
    with pytest.raises(CbfdocsError, match=name) as info:
        RiseObserverConfig(**overrides)
    assert info.match(needle)


def test_gains_are_checked_on_their_own_too():
    with pytest.raises(InvalidParameterError, match=r"alpha=1 is out of range"):
        RiseGains(alpha=1, k_d=1.0, beta=1.0)
    with pytest.raises(InvalidParameterError, match="d_max"):
        DisturbanceField({}, (), d_max=-1.0)
    robot = RiseObserverScenario()
    with pytest.raises(InvalidParameterError, match="alpha"):
        robot.set_params(alpha=0.9)


def test_every_field_is_settable_from_the_command_line():
    """``--set KEY=VALUE`` parses every field (written as its default) back to that default."""
    default = RiseObserverConfig()
    texts = {
        "point": lambda v: f"{v[0]},{v[1]}",
        "obstacles": lambda v: ";".join(",".join(str(c) for c in row) for row in v),
        "onoff": lambda v: "on" if v else "off",
        "float_or_off": lambda v: "off" if v is None else str(v),
    }
    pairs = []
    for f in dataclasses.fields(default):
        value = getattr(default, f.name)
        pairs.append(f"{f.name}={texts.get(f.metadata['kind'], str)(value)}")
    assert config_to_dict(apply_overrides(default, pairs)) == config_to_dict(default)
    changed = apply_overrides(
        default,
        ["alpha=4", "k_d=0.5", "beta=2", "gust=on", "vortex_center=1,-1", "filter=worst-case"],
    )
    assert (changed.alpha, changed.k_d, changed.beta, changed.gust) == (4.0, 0.5, 2.0, True)
    assert changed.vortex_center == (1.0, -1.0) and changed.filter == "worst-case"


def test_metrics_have_the_demo_one_fields_and_the_observer_ones():
    _, _, metrics = run(RiseObserverConfig(), steps=60)
    demo_one = {
        "min_h",
        "violations",
        "infeasible_steps",
        "reached_goal",
        "time_to_goal",
        "max_modification",
        "mean_modification",
        "deadlocks_resolved",
        "path_length",
    }
    observer = {
        "final_estimation_error",
        "bound_violations",
        "filter_bound_violations",
        "filter",
        "decay_rate",
        "first_bound_violation",
        "settling_time",
    }
    assert demo_one | observer <= metrics.keys()
    assert metrics["filter"] == "observer"


def test_same_seed_same_numbers():
    a = simulate(RiseObserverScenario(random_config(3, noise=2e-3)), steps=120)
    b = simulate(RiseObserverScenario(random_config(3, noise=2e-3)), steps=120)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.extras["d_hat"], b.extras["d_hat"])


def test_scene_and_the_seeds_five_readouts():
    robot = RiseObserverScenario()
    robot.step()
    assert isinstance(robot.scene(), Scene)
    readouts = robot.readouts()
    for key in ("safety status", "‖d̂‖ estimate", "‖d‖ actual", "CBF active", "active constraints"):
        assert key in readouts
    assert readouts["‖d‖ actual"] == "0.500 m/s"


def test_play_window_drives_the_scenario_headlessly():
    spec = DemoSpec(
        "rise-observer",
        "RISE observer",
        RiseObserverConfig,
        RiseObserverScenario,
        400,
        tuple(
            SliderSpec(k, lo, hi)
            for k, lo, hi in (
                ("alpha", 1.05, 10),
                ("k_d", 0.1, 10),
                ("beta", 0.05, 5),
                ("gamma", 0.1, 10),
                ("d_bar", 0.0, 2.0),
            )
        ),
    )
    with open_window(spec) as window:
        window.advance(5)
        window.sliders["beta"].set_val(2.0)
        window.sliders["d_bar"].set_val(1.2)
        assert window.scenario.config.beta == 2.0 and window.scenario.config.d_bar == 1.2
        window.scenario.toggle_disturbance("vortex")
        window.advance(3)
        assert "vortex" in window.readout_text()
        overlay = DisturbanceOverlay(window.ax, (-5.0, 5.0), (-3.0, 3.0))
        overlay.show_scenario(window.scenario)
        np.testing.assert_allclose(
            overlay.artists[1].U[0], window.scenario.observer.estimate(window.scenario.x)[0]
        )


# ------------------------------------------ switch schedules and the true disturbance's size


def test_switch_schedules_equal_toggling_during_the_run():
    """``wind=on@0,off@6`` on the command line is the same run as toggling wind at 6 s."""
    toggled = simulate_with_switches(RiseObserverScenario(), 200, {6.0: ("wind",)})
    scheduled = simulate(
        RiseObserverScenario(RiseObserverConfig(wind=((0.0, True), (6.0, False)))), 200
    )
    np.testing.assert_array_equal(toggled.x, scheduled.x)
    np.testing.assert_array_equal(toggled.extras["enabled"], scheduled.extras["enabled"])
    switch = round(6.0 / 0.05)
    assert scheduled.extras["enabled"][switch - 1][0] == 1.0
    assert scheduled.extras["enabled"][switch][0] == 0.0


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("on", True),
        ("off", False),
        ("on@0,off@6", ((0.0, True), (6.0, False))),
        ("on@2.5", ((2.5, True),)),
    ],
)
def test_schedules_parse_and_print_back(text, value):
    config = apply_overrides(RiseObserverConfig(), [f"gust={text}"])
    assert config.gust == value
    assert apply_overrides(RiseObserverConfig(), changed_settings(config)) == config
    assert schedule_state(value, 0.0) == (text.startswith("on") and not text.startswith("on@2"))


@pytest.mark.parametrize("text", ["on@6,off@2", "on@-1", "maybe@3", "on@x"])
def test_bad_schedules_are_named(text):
    with pytest.raises(InvalidParameterError, match="wind"):
        apply_overrides(RiseObserverConfig(), [f"wind={text}"])


def test_the_filter_bound_no_longer_clips_the_true_disturbance():
    """d_bar is the filter's assumption; d_max is the world's. Lowering d_bar leaves d alone."""
    base = RiseObserverConfig(wind_speed=0.7)
    assumed_low = dataclasses.replace(base, d_bar=0.2)
    d_base = base.make_disturbance().value(np.zeros(2), 0.0)
    d_low = assumed_low.make_disturbance().value(np.zeros(2), 0.0)
    np.testing.assert_array_equal(d_base, d_low)
    assert np.linalg.norm(d_low) == pytest.approx(0.7)
    clipped = dataclasses.replace(base, d_max=0.3).make_disturbance().value(np.zeros(2), 0.0)
    assert np.linalg.norm(clipped) == pytest.approx(0.3)
    unlimited = dataclasses.replace(base, d_max=None, vortex=True)
    assert unlimited.make_disturbance().d_max is None


def test_an_underestimated_bound_lets_the_wind_win():
    """With the true wind above the filter's d_bar, the worst-case filter is no longer safe;
    with d_bar right, it is."""
    layout = {**PRESS, "wind_speed": 0.8, "d_max": None, "filter": "worst-case"}
    right = RiseObserverScenario(RiseObserverConfig(d_bar=0.8, **layout))
    wrong = RiseObserverScenario(RiseObserverConfig(d_bar=0.2, **layout))
    assert right.metrics(simulate(right, 400))["violations"] == 0
    assert wrong.metrics(simulate(wrong, 400))["violations"] > 0

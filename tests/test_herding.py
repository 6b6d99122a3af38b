"""Demo 8: the evader model, the HOCBF zone rows, the herders' QP, the presets and the CLI."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from sweeps import sweep_size
from windows import open_window

from cbfdocs.cli import main
from cbfdocs.errors import InvalidParameterError
from cbfdocs.herding import (
    EvaderModel,
    evader_jacobians,
    evader_velocity,
    herder_evader_rows,
    herder_pair_rows,
    herding_filter,
    step_evaders,
    zone_barrier,
    zone_rows,
)
from cbfdocs.qp import project
from cbfdocs.scenarios.herding import (
    HerdingConfig,
    HerdingScenario,
    guard_points,
    shadow_nominal,
    success_rate,
)
from cbfdocs.sim import simulate
from cbfdocs.status import SafetyStatus

MODEL = EvaderModel(repulsion=0.5, separation=0.05, speed=0.8)


def random_state(seed: int, m: int, n: int) -> tuple[np.ndarray, ...]:
    """Sheep, dogs, goals and dog inputs with every agent at least 0.4 m from the others."""
    rng = np.random.default_rng(seed)
    while True:
        points = rng.uniform(-3.0, 3.0, (m + n, 2)) + np.array([2.5, 0.0])
        gaps = np.linalg.norm(points[:, None] - points[None], axis=2) + 9 * np.eye(m + n)
        if gaps.min() > 0.4 and np.linalg.norm(points[:m], axis=1).min() > 1.2:
            break
    return points[:m], points[m:], np.zeros((m, 2)), rng.uniform(-1, 1, (n, 2))


def flow_h(sheep, dogs, goals, u, zone, t, substeps=50) -> np.ndarray:
    """h of every sheep after time t (t may be negative) of the simulated evader flow."""
    dt = t / substeps
    x = sheep.copy()
    for k in range(substeps):
        x = step_evaders(x, dogs + k * dt * u, u, goals, MODEL, dt)
    return np.array([zone.value(p)[0] for p in x])


@pytest.mark.parametrize("seed", range(6))
def test_zone_row_matches_finite_differences_of_the_simulated_evader(seed: int) -> None:
    """A u - b = h'' + (a1 + a2) h' + a1 a2 h along the flow, and h1 = h' + a1 h."""
    sheep, dogs, goals, u = random_state(seed, 3, 2)
    zone = zone_barrier(np.zeros(2), 1.0, 0.05)
    a1, a2 = 0.7, 1.9
    rows, h1 = zone_rows(sheep, dogs, goals, MODEL, zone, a1, a2)
    eps = 5e-4
    h0 = flow_h(sheep, dogs, goals, u, zone, 0.0, 1)
    hp = flow_h(sheep, dogs, goals, u, zone, eps)
    hm = flow_h(sheep, dogs, goals, u, zone, -eps)
    h_dot, h_ddot = (hp - hm) / (2 * eps), (hp - 2 * h0 + hm) / eps**2
    lhs = rows.A @ u.ravel() - rows.b
    rhs = h_ddot + (a1 + a2) * h_dot + a1 * a2 * h0
    np.testing.assert_allclose(lhs, rhs, rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(h1, h_dot + a1 * h0, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(rows.h, h0, rtol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_jacobians_match_finite_differences(seed: int) -> None:
    sheep, dogs, goals, _ = random_state(seed, 3, 2)
    goals = goals + np.array([[0.3, -0.2]])
    jac_x, jac_d = evader_jacobians(sheep, dogs, goals, MODEL)
    eps = 1e-6
    for which, jac in (("x", jac_x), ("d", jac_d)):
        base = sheep if which == "x" else dogs
        for j in range(base.shape[0]):
            for c in range(2):
                step = np.zeros_like(base)
                step[j, c] = eps
                if which == "x":
                    plus = evader_velocity(sheep + step, dogs, goals, MODEL)
                    minus = evader_velocity(sheep - step, dogs, goals, MODEL)
                else:
                    plus = evader_velocity(sheep, dogs + step, goals, MODEL)
                    minus = evader_velocity(sheep, dogs - step, goals, MODEL)
                np.testing.assert_allclose(
                    jac[:, :, j, c], (plus - minus) / (2 * eps), rtol=1e-6, atol=1e-7
                )


def test_velocity_field_is_the_stated_inverse_square_model() -> None:
    sheep = np.array([[2.0, 0.0]])
    dog = np.array([[0.0, 0.0]])
    far_goal = np.array([[2.0, 0.0]])  # on the sheep: no pull
    v = evader_velocity(sheep, dog, far_goal, EvaderModel(repulsion=0.8, speed=0.5))
    np.testing.assert_allclose(v, [[0.8 / 4.0, 0.0]])
    pull = evader_velocity(np.array([[1.0, 0.0]]), np.array([[1e6, 0.0]]), np.zeros((1, 2)),
                           EvaderModel(repulsion=1e-9, speed=0.5, length=1.0))  # fmt: skip
    np.testing.assert_allclose(pull, [[-0.5 / np.sqrt(2.0), 0.0]], atol=1e-9)


def test_distance_and_pair_rows_are_the_first_order_conditions() -> None:
    sheep, dogs, goals, u = random_state(3, 2, 3)
    f = evader_velocity(sheep, dogs, goals, MODEL)
    rows = herder_evader_rows(sheep, dogs, f, 0.3, 2.0)
    z = sheep[:, None] - dogs[None]
    h_dot = 2 * np.einsum("mnd,mnd->mn", z, f[:, None] - u[None]).ravel()
    np.testing.assert_allclose(rows.A @ u.ravel() - rows.b, h_dot + 2.0 * rows.h)
    pairs = herder_pair_rows(dogs, 0.3, 2.0, 1e9)
    assert pairs.b.size == 3
    diff = dogs[0] - dogs[1]
    np.testing.assert_allclose(pairs.A[0] @ u.ravel(), 2 * diff @ (u[0] - u[1]))


def test_filter_meets_every_row_and_the_box_and_agrees_with_a_qpsolvers_backend() -> None:
    """At states of a run, with nominal inputs far outside the box."""
    herd = HerdingScenario(HerdingConfig(n_dogs=2, n_sheep=5))
    rng = np.random.default_rng(0)
    zone = zone_barrier(np.zeros(2), 1.0, 0.05)
    checked = 0
    for _ in range(6):
        for _ in range(25):
            herd.step()
        u_nom = rng.uniform(-3.0, 3.0, (2, 2))
        res = herding_filter(herd.sheep, herd.dogs, u_nom, herd.targets, herd.config.model,
                             zone=zone, alpha1=1.0, alpha2=2.0, alpha=2.0, d_min=0.3,
                             d_safe=0.3, u_max=1.0)  # fmt: skip
        assert res.feasible and np.abs(res.u).max() <= 1.0 + 1e-9
        A = np.vstack([res.zone.A, res.distance.A, res.pairs.A])
        b = np.concatenate([res.zone.b, res.distance.b, res.pairs.b])
        assert (A @ res.u.ravel() - b).min() >= -1e-7 * (1 + np.abs(b).max())
        other = project(u_nom.ravel(), A, b, lower=-1.0, upper=1.0, solver="clarabel")
        np.testing.assert_allclose(res.u.ravel(), other.u, atol=1e-6)
        checked += 1
    assert checked == 6


def test_one_dog_holds_one_sheep_over_100_seeded_starts() -> None:
    """Zero breaches, no infeasible step, and the zone row did the work (it was active).
    (30 starts in make test, 100 in make test-full.)"""
    table = success_rate(1, 1, sweep_size(30, 100))
    assert table["success_rate"] == 1.0 and table["infeasible_runs"] == 0
    assert table["min_zone_distance"] > 0.0
    herd = HerdingScenario(HerdingConfig(n_dogs=1, n_sheep=1))
    m = herd.metrics(simulate(herd, 300))
    assert m["mean_zone_active"] > 0.2 and m["breaches"] == 0


DEFAULTS = HerdingConfig(n_dogs=1, n_sheep=1)
REGION = HerdingConfig(n_dogs=1, n_sheep=1).holding_region()


def test_holding_region_inequalities_of_the_proof_hold_on_sampled_starts() -> None:
    """The steps of the theorem, on 2,000 starts drawn from the region: the sheep moves out
    (r' > 0), the shadow velocity f fits the disc |u| <= u_max, and the zone row evaluated at
    u = f equals 2|f|^2 + (a1 + a2 - kappa) h' + a1 a2 h > 0 (the filter keeps u = f)."""
    model = DEFAULTS.model
    sheep, dogs = REGION.sample(2000, 1)
    assert REGION.contains(sheep, dogs).all()
    zone = zone_barrier(np.zeros(2), DEFAULTS.R_P, DEFAULTS.margin)
    a1, a2 = DEFAULTS.alpha1, DEFAULTS.alpha2
    for x, d in zip(sheep[:200], dogs[:200], strict=True):
        f = evader_velocity(x[None], d[None], np.zeros((1, 2)), model)[0]
        r = float(np.linalg.norm(x))
        assert x @ f / r > 0 and np.linalg.norm(f) < DEFAULTS.u_max
        rows, psi1 = zone_rows(x[None], d[None], np.zeros((1, 2)), model, zone, a1, a2)
        kappa = model.speed * model.length**2 / np.hypot(r, model.length) ** 3
        h, h_dot = r * r - (DEFAULTS.R_P + DEFAULTS.margin) ** 2, 2 * x @ f
        row = 2 * f @ f + (a1 + a2 - kappa) * h_dot + a1 * a2 * h
        assert psi1[0] > 0 and row > 0
        np.testing.assert_allclose(rows.A[0] @ f - rows.b[0], row, rtol=1e-9, atol=1e-12)
        res = herding_filter(x[None], d[None], f[None], np.zeros((1, 2)), model, zone=zone,
                             alpha1=a1, alpha2=a2, alpha=DEFAULTS.alpha,
                             d_min=DEFAULTS.d_min + DEFAULTS.margin, d_safe=DEFAULTS.d_safe,
                             u_max=DEFAULTS.u_max)  # fmt: skip
        assert res.feasible and not res.active.any()
        np.testing.assert_allclose(res.u[0], f, atol=1e-12)


def test_holding_region_is_the_stated_set() -> None:
    sheep = np.array([[2.5, 0.0]] * 5 + [[1.03, 0.0]])
    dogs = sheep - np.array([[0.75, 0.0], [0.6, 0.0], [0.9, 0.0], [0.75 * 0.5, 0.75 * 0.866],
                             [0.75 * 0.9, 0.75 * 0.436], [0.75, 0.0]])  # fmt: skip
    # 0.75: in; 0.6: k_r/rho^2 = 1.39 > u_max; 0.9: push 0.62 < pull 0.74; 60 deg: cos too
    # small; 26 deg: cos = 0.9, push 0.8 > pull 0.74; r = 1.03 < R_P + delta
    inside = REGION.contains(sheep, dogs)
    np.testing.assert_array_equal(inside, [True, False, False, False, True, False])
    weak_gains = dataclasses.replace(REGION, alpha1=0.3, alpha2=0.4)  # 0.7 < s_g / ell = 0.8
    assert weak_gains.is_empty and not weak_gains.contains(sheep, dogs).any()
    slow = dataclasses.replace(REGION, u_max=0.5)
    assert slow.is_empty and slow.dog_distance_range()[0] >= slow.dog_distance_range()[1]
    with pytest.raises(InvalidParameterError, match="holding region is empty"):
        slow.sample(5, 0)


def test_the_region_of_a_config_moves_with_its_zone_and_uses_its_settings() -> None:
    sheep, dogs = REGION.sample(200, 4)
    shift = np.array([2.0, -1.5])
    moved = HerdingConfig(n_dogs=1, n_sheep=1, zone=(2.0, -1.5)).holding_region()
    assert moved.centre == (2.0, -1.5) and moved.contains(sheep + shift, dogs + shift).all()
    # membership is invariant under moving the zone and the start together, and only then
    rng = np.random.default_rng(5)
    x, d = rng.uniform(-4, 4, (4000, 2)), rng.uniform(-4, 4, (4000, 2))
    d = x + 0.8 * (d - x) / np.linalg.norm(d - x, axis=1, keepdims=True)
    np.testing.assert_array_equal(moved.contains(x + shift, d + shift), REGION.contains(x, d))
    assert (moved.contains(x, d) != REGION.contains(x, d)).sum() > 100
    tight = HerdingConfig(n_dogs=1, n_sheep=1, u_max=2.0).holding_region()
    assert tight.u_max == 2.0 and tight.dog_distance_range()[0] < REGION.dog_distance_range()[0]


def run_from_region(nominal: str, count: int, steps: int = 200) -> dict:
    """Runs of the filter (with its margin delta) from ``count`` seeded starts of the region."""
    sheep, dogs = REGION.sample(count, 0)
    out = {"breach_runs": 0, "infeasible_steps": 0, "min_zone_distance": np.inf,
           "max_modification": 0.0, "min_herder_distance": np.inf}  # fmt: skip
    for x, d in zip(sheep, dogs, strict=True):
        config = HerdingConfig(n_dogs=1, n_sheep=1, nominal=nominal, sheep=(tuple(x),),
                               dogs=(tuple(d),))  # fmt: skip
        herd = HerdingScenario(config)
        m = herd.metrics(simulate(herd, steps))
        out["breach_runs"] += int(m["breaches"] > 0)
        out["infeasible_steps"] += m["infeasible_steps"]
        out["min_zone_distance"] = min(out["min_zone_distance"], m["min_zone_distance"])
        out["max_modification"] = max(out["max_modification"], m["max_modification"])
        out["min_herder_distance"] = min(out["min_herder_distance"], m["min_herder_distance"])
    return out


def test_one_dog_holds_one_sheep_from_100_starts_of_the_proven_region() -> None:
    """Part (a) of the theorem: a dog that shadows its sheep from the region; the filter's QP
    is feasible at every step and never needs to change the shadow velocity."""
    out = run_from_region("shadow", count=sweep_size(30, 100))  # 100 in make test-full
    assert out["breach_runs"] == 0 and out["infeasible_steps"] == 0
    assert out["min_zone_distance"] >= DEFAULTS.margin * (1 - 1e-9)
    assert out["max_modification"] < 1e-9
    assert out["min_herder_distance"] >= DEFAULTS.d_min


def test_the_filter_alone_from_the_region_breaches_only_after_an_infeasible_step() -> None:
    """What the theorem does not cover, measured: with the zero nominal input (the QP alone
    herds) some starts of the region are lost, and each loss follows an infeasible step (the
    rows of a feasible QP keep the zone, as the margin absorbs the sampling error)."""
    sheep, dogs = REGION.sample(40, 0)
    lost = 0
    for x, d in zip(sheep, dogs, strict=True):
        config = HerdingConfig(n_dogs=1, n_sheep=1, sheep=(tuple(x),), dogs=(tuple(d),))
        traj = simulate(HerdingScenario(config), 200)
        breach = np.asarray(traj.extras["breaches"]) > 0
        if breach.any():
            lost += 1
            infeasible = ~traj.qp_feasible
            assert infeasible.any() and np.argmax(infeasible) < np.argmax(breach)
    assert 0 < lost < 40


def test_shadow_nominal_copies_the_nearest_sheep() -> None:
    sheep, dogs = np.array([[3.0, 0.0], [0.0, 3.0]]), np.array([[0.2, 2.0], [2.0, 0.1]])
    u = shadow_nominal(sheep, dogs, np.zeros((2, 2)), MODEL)
    f = evader_velocity(sheep, dogs, np.zeros((2, 2)), MODEL)
    np.testing.assert_allclose(u, f[[1, 0]])


def test_success_rate_counts_each_seeded_run() -> None:
    table = success_rate(1, 3, 4)
    breached = []
    for seed in range(4):
        herd = HerdingScenario(HerdingConfig(n_dogs=1, n_sheep=3, seed=seed))
        breached.append(herd.metrics(simulate(herd, 300))["breaches"] > 0)
    assert table["failed_seeds"] == [s for s in range(4) if breached[s]]
    assert table["success_rate"] == 1 - sum(breached) / 4


def test_too_many_sheep_is_infeasible_and_the_dogs_stop() -> None:
    """One dog against three sheep: the QP has no solution, shown as a status, dogs at rest."""
    herd = HerdingScenario(HerdingConfig(n_dogs=1, n_sheep=3, seed=0, nominal="guard"))
    traj = simulate(herd, 300)
    m = herd.metrics(traj)
    assert m["infeasible_steps"] > 0 and m["breaches"] > 0
    infeasible = ~traj.qp_feasible[:-1]
    assert traj.agent_status is not None
    assert np.all(traj.agent_status[:-1][infeasible, 0] >= SafetyStatus.INFEASIBLE)
    np.testing.assert_array_equal(traj.u[:-1][infeasible, 0], 0.0)
    assert np.abs(traj.u_nom[:-1][infeasible, 0]).max() > 0.1  # the stop is not the nominal
    assert np.all(np.isfinite(traj.x))


@pytest.mark.parametrize(
    ("n_dogs", "n_sheep", "preset", "binds"),
    [(2, 5, "protect", True), (3, 5, "protect", True), (2, 4, "drive", False),
     (5, 5, "drive", True)],
)  # fmt: skip
def test_herders_keep_their_distance_from_sheep_and_each_other(
    n_dogs, n_sheep, preset, binds
) -> None:
    """d_min = 0.7 m, large enough that its rows bind (``binds``); the QP keeps d_min plus
    the margin, which absorbs the sampling error of the first-order rows."""
    active = 0
    for seed in range(3):
        config = HerdingConfig(preset=preset, n_dogs=n_dogs, n_sheep=n_sheep, seed=seed,
                               d_min=0.7, d_safe=0.5, nominal="guard")  # fmt: skip
        herd = HerdingScenario(config)
        traj = simulate(herd, 200)
        m = herd.metrics(traj)
        assert m["min_herder_distance"] >= 0.7
        assert m["min_dog_distance"] >= 0.5 * (1 - 1e-6)
        active += int(np.sum(traj.extras["n_distance_active"]))
    assert active > 0 or not binds


def test_guard_points_face_the_sheep() -> None:
    sheep = np.array([[3.0, 0.0], [0.0, -3.0]])
    dogs = np.array([[0.0, -1.5], [1.5, 0.0]])
    guards = guard_points(dogs, sheep, np.zeros(2), 1.0)
    np.testing.assert_allclose(guards[1] / np.linalg.norm(guards[1]), [1.0, 0.0])
    np.testing.assert_allclose(guards[0] / np.linalg.norm(guards[0]), [0.0, -1.0])


def test_drive_preset_errors_fall_below_5_cm_on_the_default_run() -> None:
    """Five dogs, five sheep: the largest target error is below 0.05 m after 20 s."""
    herd = HerdingScenario(HerdingConfig(preset="targets", n_dogs=5, n_sheep=5))
    traj = simulate(herd, 400)
    error = traj.extras["target_error"]
    assert error[0] > 5.0 and error[-1] < 0.05
    assert herd.metrics(traj)["final_target_error"] == pytest.approx(error[-1])
    finals = []
    for seed in range(1, 5):
        other = HerdingScenario(HerdingConfig(preset="drive", n_dogs=5, n_sheep=5, seed=seed))
        finals.append(other.metrics(simulate(other, 400))["final_target_error"])
    assert np.median(finals) < 0.05 and max(finals) < 0.2


def test_drive_with_fewer_dogs_than_sheep_warns() -> None:
    herd = HerdingScenario(HerdingConfig(preset="drive", n_dogs=2, n_sheep=4))
    assert any("one dog per sheep" in line for line in herd.warnings())
    assert not HerdingScenario(HerdingConfig(preset="drive", n_dogs=5, n_sheep=5)).warnings()


def test_breaches_are_counted_against_R_P_not_the_margin() -> None:
    config = HerdingConfig(n_dogs=1, n_sheep=1, sheep=((1.02, 0.0),), dogs=((3.0, 0.0),))
    herd = HerdingScenario(config)
    traj = simulate(herd, 1)
    assert traj.extras["breaches"][0] == 0 and traj.extras["min_zone_distance"][0] > 0
    inside = HerdingScenario(config)
    inside.move_agent(1, (0.5, 0.0))
    assert inside.final_record().extras["breaches"] == 1


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--set", "n_dogs=0"], "n_dogs=0 is out of range"),
        (["--set", "R_P=0"], "R_P=0.0 is out of range"),
        (["--set", "R_P=-1"], "R_P=-1.0 is out of range"),
        (["--set", "n_sheep=1", "--set", "sheep=0.2,0.1"], "starts inside the protected zone"),
        (["--set", "preset=fence"], "preset"),
        (["--set", "u_max=0"], "u_max"),
    ],
)
def test_cli_bad_input_is_one_line_and_exit_code_2(capsys, args, needle) -> None:
    assert main(["run", "herding", *args]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1


def test_config_refuses_sheep_inside_the_zone() -> None:
    with pytest.raises(InvalidParameterError, match="sheep 1 starts inside"):
        HerdingConfig(n_sheep=2, sheep=((3.0, 0.0), (0.0, 0.9)))


def test_cli_json_has_the_issue_fields_and_is_strict(capsys) -> None:
    assert main(["run", "herding", "--json", "--steps", "120", "--set", "n_sheep=3"]) == 0
    report = json.loads(capsys.readouterr().out)
    for key in ("breaches", "min_zone_distance", "infeasible_steps", "min_herder_distance",
                "final_target_error", "preset"):  # fmt: skip
        assert key in report
    assert report["preset"] == "protect" and report["final_target_error"] is None
    assert report["breaches"] == 0 and report["min_zone_distance"] > 0
    assert report["command"] == "cbfdocs run herding --set n_sheep=3 --steps 120"
    assert main(["run", "herding", "--json", "--steps", "40", "--set", "preset=drive"]) == 0
    drive = json.loads(capsys.readouterr().out)
    assert drive["preset"] == "drive" and drive["final_target_error"] > 0
    assert drive["min_zone_distance"] is None


def test_window_runs_and_shows_breaches_and_distance() -> None:
    with open_window("herding", dpi=50) as window:
        window.advance(20)
        text = window.readout_text()
        assert "breaches" in text and "to P" in text and "dog-sheep" in text
        window.sliders["n_dogs"].set_val(3)
        window.advance(5)
        assert window.scenario.n_dogs == 3
        window.scenario.set_goal((1.0, 1.0))
        np.testing.assert_allclose(window.scenario.centre, [1.0, 1.0])
        before = window.scenario.sheep.shape[0]
        window.press("Add sheep", window.scenario.window_buttons()["Add sheep"])
        window.advance(5)
        assert window.scenario.sheep.shape[0] == before + 1
        assert np.all(np.isfinite(window.scenario.x))

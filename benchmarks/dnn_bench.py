"""Section 5: cost of one control step of the adaptive DNN-CBF, against the plain way.

One control step of demo 4 with feedback is: the network and its Jacobian at the robot, the
least-squares step of the gain :math:`\\Gamma` and of :math:`\\hat\\theta`, and the safety QP.
The demo's way (:class:`cbfdocs.learning.DNN`, :class:`cbfdocs.learning.LeastSquaresAdaptation`)
takes the Jacobian by one reverse pass over a copy of the weights per output and propagates
:math:`\\Gamma` itself, solving only an ``n x n`` system. The reference is written the plain
way, in the same process: one reverse pass per output in a Python loop, and
:math:`\\Gamma^{-1}` accumulated and inverted (``torch.linalg.inv``, ``p x p``) at every step.
Both run the same data, the same QP and the same single torch thread, for the default network
(2-16-16-2, p = 354) and one four times wider (2-64-64-2, p = 4482).
"""

from __future__ import annotations

import numpy as np
import torch

from cbfdocs.learning import DNN, LeastSquaresAdaptation, NetworkShape
from cbfdocs.qp import project

from .report import goal_line, say, section, table
from .timing import Timing, format_seconds, measure, measure_pair, time_each

__all__ = ["run_dnn_section"]

DT = 0.05
GOAL_SPEEDUP = 5.0
X = np.array([0.4, -1.1])
TARGET = np.array([0.3, -0.2])  # f_hat at X: both steps learn it, as the demo learns f
A = np.array([[-1.0, 0.3], [0.2, -1.0], [0.7, 0.7]])
B = np.array([-0.5, -0.4, -2.0])


class PlainStep:
    """The reference: per-output autograd loop and an explicit inverse of :math:`\\Gamma^{-1}`."""

    def __init__(self, net: DNN, gain0: float = 1.0) -> None:
        self.net = net
        self.Gamma_inv = torch.eye(net.n_params, dtype=torch.float64) / gain0

    def jacobian(self) -> tuple[np.ndarray, torch.Tensor]:
        y = self.net.forward(torch.as_tensor(X))
        rows = []
        for i in range(y.shape[0]):
            grads = torch.autograd.grad(y[i], self.net._views, retain_graph=i + 1 < y.shape[0])
            rows.append(torch.cat([g.reshape(-1) for g in grads]))
        return y.detach().numpy(), torch.stack(rows)

    def adapt(self, J: torch.Tensor, residual: np.ndarray) -> None:
        with torch.no_grad():
            self.Gamma_inv.mul_(0.99).add_(DT * (J.T @ J))
            Gamma = torch.linalg.inv(self.Gamma_inv)
            step = DT * (Gamma @ (J.T @ torch.as_tensor(residual)))
            self.net.theta.add_(step)

    def step(self) -> None:
        phi, J = self.jacobian()
        self.adapt(J, TARGET - phi)
        project(-phi, A, B, lower=-1.5, upper=1.5)


class DemoStep:
    """The demo's step: batched Jacobian, :class:`LeastSquaresAdaptation`, the same QP."""

    def __init__(self, net: DNN) -> None:
        self.net = net
        self.law = LeastSquaresAdaptation(net.n_params, 1.0, 100.0, 0.5, 1e-3, 50.0)

    def step(self) -> None:
        phi, J = self.net.value_and_jacobian(X)
        self.law.step(self.net.theta, J, TARGET - phi, DT)
        project(-phi, A, B, lower=-1.5, upper=1.5)


def _parts(net: DNN, wide: bool) -> tuple[dict[str, Timing], float]:
    """Times of the parts of one step, the demo's way and the plain way, and the speed-up.

    The speed-up is the plain step's time over the demo's: at the default size from
    alternating rounds of the two (:func:`measure_pair`), at the wide size from single calls
    (one plain step takes seconds there).
    """
    demo, plain = DemoStep(net), PlainStep(DNN(net.shape, seed=0))
    phi, J = net.value_and_jacobian(X)
    out = {
        "network value (numpy path)": measure(lambda: net.value(X)),
        "Jacobian, one reverse pass (weight copies)": measure(lambda: net.value_and_jacobian(X)),
        "Jacobian, loop over outputs": measure(plain.jacobian),  # the same weights
        "Gamma step (Riccati form)": measure(
            lambda: demo.law.step(net.theta, J, np.zeros(2), DT), max_total_time=3.0
        ),
        "QP (3 rows + box)": measure(lambda: project(-phi, A, B, lower=-1.5, upper=1.5)),
    }
    if wide:  # one p x p inverse of p = 4482 takes seconds: time a couple of calls
        out["Gamma step (explicit inverse)"] = time_each(
            lambda: plain.adapt(J, np.zeros(2)), 2, warmup=0
        )
        out["control step, demo's way"] = time_each(demo.step, 5, warmup=1)
        out["control step, plain way"] = time_each(plain.step, 2, warmup=0)
        speedup = out["control step, plain way"].median / out["control step, demo's way"].median
    else:
        out["Gamma step (explicit inverse)"] = measure(lambda: plain.adapt(J, np.zeros(2)))
        ours, theirs, speedup = measure_pair(demo.step, plain.step)
        out["control step, demo's way"], out["control step, plain way"] = ours, theirs
    return out, speedup


def run_dnn_section() -> None:
    """Print the per-step costs at two network sizes and the speed-up goal."""
    say(section("adaptive DNN-CBF: cost per control step (1 torch thread)"))
    rows = []
    ratios = {}
    for label, shape, wide in (
        ("2-16-16-2", NetworkShape(2, 2, 16, 1), False),
        ("2-64-64-2", NetworkShape(2, 2, 64, 1), True),
    ):
        net = DNN(shape, seed=0)
        parts, ratio = _parts(net, wide)
        for name, timing in parts.items():
            rows.append([f"{label} (p = {shape.n_params})", name, format_seconds(timing.median)])
        ratios[label] = ratio
        rows.append([f"{label} (p = {shape.n_params})", "speed-up of the step", f"{ratio:.1f}x"])
        memory = 8 * shape.n_params**2 / 1e6
        rows.append([f"{label} (p = {shape.n_params})", "memory of Gamma", f"{memory:.1f} MB"])
    say(table(["network", "what", "median"], rows))
    say(
        goal_line(
            f"a control step at the default size >= {GOAL_SPEEDUP:g}x faster than the plain way",
            ratios["2-16-16-2"] >= GOAL_SPEEDUP,
            f"{ratios['2-16-16-2']:.1f}x; 4x wider: {ratios['2-64-64-2']:.0f}x",
        )
    )

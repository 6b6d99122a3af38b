r"""The online deep neural network of the adaptive DNN-CBF demo, in torch.

Three pieces, one per equation of the theory page (:doc:`/theory/adaptive_dnn_cbf`):

* :class:`DNN`, the network :math:`\Phi(x, \theta)`: an input layer, ``blocks`` residual
  blocks and a linear output layer, with the smooth activation :math:`\tanh` (so that every
  Jacobian exists), He initialisation, and a smooth radial saturation of the output,

  .. math::

      \Phi(x, \theta) = \operatorname{ssat}_c(y), \qquad
      \operatorname{ssat}_c(y) = \frac{y}{\sqrt{1 + \|y\|^2 / c^2}}, \qquad
      \|\Phi\| < c,

  in place of a hard cap :math:`\|\Phi\| \le c`, whose Jacobian would not exist on the cap.
  :meth:`DNN.value_and_jacobian` returns :math:`\Phi` and
  :math:`\Phi' = \partial\Phi/\partial\theta` from torch's autograd, in float64.
* :class:`DerivativeEstimator`, the state-derivative estimator

  .. math::

      \dot{\hat x} = \hat f + g u + k_x \tilde x, \qquad
      \hat f(t) = \hat f(0) + k_f\big(\tilde x(t) - \tilde x(0)\big)
      + \int_0^t (k_f k_x + 1)\,\tilde x\,d\tau,

  the integrated form of :math:`\dot{\hat f} = k_f(\dot{\tilde x} + k_x\tilde x) + \tilde x`,
  which needs no measured derivative; :func:`estimator_contraction` and
  :class:`EstimatorBound` give the bound on its error that the safety filter uses.
* :class:`LeastSquaresAdaptation`, the least-squares law

  .. math::

      \dot{\hat\theta} = \operatorname{proj}\Big(\Gamma\big[-k_\theta\hat\theta
      + \Phi'^\top(\hat f - \Phi)\big]\Big), \qquad
      \dot\Gamma = \beta\,\Gamma - \Gamma\,\Phi'^\top\Phi'\,\Gamma, \qquad
      \beta = \beta_0\big(1 - \|\Gamma\|/\kappa_0\big),

  discretised so that :math:`\Gamma` is propagated itself (no :math:`p \times p` inverse: the
  only matrix inverted is :math:`n \times n`, with :math:`n` the number of outputs), stays
  symmetric positive definite and :math:`\|\Gamma\| \le \kappa_0`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from scipy.linalg.lapack import dpotrf, dtrtri

from .errors import (
    DefectError,
    InvalidParameterError,
    check_finite_array,
    check_int,
    check_positive,
)

__all__ = [
    "DNN",
    "DerivativeEstimator",
    "EstimatorBound",
    "LeastSquaresAdaptation",
    "NetworkShape",
    "estimator_contraction",
    "finite_difference_jacobian",
    "soft_saturation",
]

DTYPE = torch.float64
# The tensors of this demo are small (a network of a few hundred parameters, one input at a
# time): one thread is fastest, and on a shared machine several threads only spin against
# each other (measured: a control step takes 8x longer with two threads on two busy cores).
torch.set_num_threads(1)
_ONE = torch.ones((), dtype=DTYPE)


@dataclass(frozen=True)
class NetworkShape:
    """Sizes of the network :math:`\\Phi`: inputs, outputs, hidden width, residual blocks.

    Parameters
    ----------
    n_in : int
        Input dimension (>= 1).
    n_out : int
        Output dimension (>= 1).
    hidden : int
        Width of every hidden layer (>= 1).
    blocks : int
        Number of residual blocks (>= 0).
    """

    n_in: int = 2
    n_out: int = 2
    hidden: int = 16
    blocks: int = 1

    def __post_init__(self) -> None:
        check_int("n_in", self.n_in, 1)
        check_int("n_out", self.n_out, 1)
        check_int("hidden", self.hidden, 1)
        check_int("blocks", self.blocks, 0)

    def layer_shapes(self) -> list[tuple[int, ...]]:
        """Shapes of ``W0, b0, W1, b1, ..., W_out, b_out`` in the order of ``theta``."""
        w = self.hidden
        shapes: list[tuple[int, ...]] = [(w, self.n_in), (w,)]
        for _ in range(self.blocks):
            shapes += [(w, w), (w,)]
        return [*shapes, (self.n_out, w), (self.n_out,)]

    @property
    def n_params(self) -> int:
        """Number of parameters :math:`p` (:math:`\\Gamma` is :math:`p \\times p`)."""
        return int(sum(math.prod(s) for s in self.layer_shapes()))


def soft_saturation(y: Any, cap: float) -> Any:
    r"""The smooth radial saturation :math:`y / \sqrt{1 + \|y\|^2/c^2}` (norm below ``cap``).

    Works on numpy arrays and torch tensors of shape ``(..., n)``. It is the identity to
    second order (:math:`\operatorname{ssat}_c(y) = y + O(\|y\|^3/c^2)`), strictly inside the
    ball of radius :math:`c`, and smooth, unlike the clip :math:`y\min\{1, c/\|y\|\}`.

    Parameters
    ----------
    y : numpy.ndarray or torch.Tensor, shape (..., n)
        Vectors to saturate.
    cap : float
        The radius :math:`c > 0`.

    Returns
    -------
    numpy.ndarray or torch.Tensor
        Same type and shape as ``y``.
    """
    if isinstance(y, np.ndarray):
        return y / np.sqrt(1.0 + (y * y).sum(-1, keepdims=True) / (cap * cap))
    # torch: five autograd nodes (the cost of the Jacobian's reverse pass is per node)
    squared = (y * y).sum(-1, True)
    return y * torch.rsqrt(torch.add(_ONE, squared, alpha=1.0 / (cap * cap)))


def _affine(W: Any, b: Any, h: Any) -> Any:
    """:math:`W h + b` on column vectors: ``h`` of shape ``(..., cols, 1)``, ``b`` of
    ``(..., rows, 1)``. In torch one fused call for one input (``addmm``) and for one input
    per copy of the weights (``W`` of shape ``(n, rows, cols)``: ``baddbmm``)."""
    if isinstance(h, torch.Tensor):
        if W.ndim == 3:
            return torch.baddbmm(b, W, h)
        if h.ndim == 2:
            return torch.addmm(b, W, h)
    return W @ h + b


def _forward(params: Sequence[Any], s: Any, blocks: int, cap: float, tanh: Callable) -> Any:
    """The network on scaled inputs ``s`` (shape ``(..., n_in)``), numpy or torch alike.

    ``params`` are the layers in column form (biases of shape ``(rows, 1)``), so that every
    affine map is one matrix product on the column ``s[..., None]``."""
    h = tanh(_affine(params[0], params[1], s[..., None]))
    for k in range(blocks):
        h = h + tanh(_affine(params[2 + 2 * k], params[3 + 2 * k], h))
    return soft_saturation(_affine(params[-2], params[-1], h)[..., 0], cap)


def _column_shape(shape: tuple[int, ...]) -> tuple[int, ...]:
    """A layer's shape in column form: a bias ``(rows,)`` becomes ``(rows, 1)``."""
    return shape if len(shape) == 2 else (shape[0], 1)


class DNN:
    r"""The network :math:`\Phi(x, \theta)` with a flat float64 parameter vector ``theta``.

    .. math::

        h_0 = \tanh(W_0 x/s + b_0), \qquad h_k = h_{k-1} + \tanh(W_k h_{k-1} + b_k)
        \ (k = 1, \dots, B), \qquad \Phi = \operatorname{ssat}_c(W_{B+1} h_B + b_{B+1}).

    The inputs are divided by ``input_scale`` :math:`s` (a fixed part of the architecture) so
    that the first layer sees numbers of order one on the workspace.

    Parameters
    ----------
    shape : NetworkShape
        Sizes.
    theta : array_like, shape (p,), optional
        Parameters (default: :meth:`he_init` with ``seed``).
    input_scale : float, optional
        :math:`s > 0`, in units of the input.
    cap : float, optional
        Saturation radius :math:`c > 0` of the output (CBF Lab's cap is 10).
    seed : int, optional
        Seed of the He initialisation when ``theta`` is not given.

    Examples
    --------
    >>> import numpy as np
    >>> from cbfdocs.learning import DNN, NetworkShape
    >>> net = DNN(NetworkShape(hidden=16, blocks=1), seed=0)
    >>> net.n_params
    354
    >>> phi, J = net.value_and_jacobian(np.array([0.5, -1.0]))
    >>> phi.shape, tuple(J.shape)  # J is a float64 torch tensor
    ((2,), (2, 354))
    """

    def __init__(
        self,
        shape: NetworkShape,
        theta: Any = None,
        *,
        input_scale: float = 5.0,
        cap: float = 10.0,
        seed: int = 0,
    ) -> None:
        self.shape = shape
        self.input_scale = check_positive("input_scale", input_scale)
        self.cap = check_positive("phi_cap", cap)
        if theta is None:
            theta = self.he_init(shape, seed)
        values = torch.as_tensor(np.asarray(theta, dtype=float), dtype=DTYPE)
        if values.shape != (shape.n_params,):
            raise InvalidParameterError(
                f"theta must have {shape.n_params} entries for {shape}, got {tuple(values.shape)}"
            )
        # theta holds the values; the layers are views of it that autograd treats as leaves
        # (they share its memory, so an in-place update of theta is seen by every layer)
        self.theta = values.clone()
        self._views = self._layer_views(self.theta)
        for view in self._views:
            view.requires_grad_(True)
        self._np_views = [v.detach().numpy() for v in self._views]
        # value_and_jacobian's n_out copies of the weights: one (n_out, p) buffer refreshed
        # from theta by one copy per call; its layer views are the leaves of that graph
        n = shape.n_out
        self._copies = torch.empty(n, shape.n_params, dtype=DTYPE)
        self._copy_views = self._layer_views(self._copies)
        for view in self._copy_views:
            view.requires_grad_(True)
        self._identity = torch.eye(n, dtype=DTYPE)

    def _layer_views(self, flat: torch.Tensor) -> list[torch.Tensor]:
        """Views of the last axis of ``flat`` (``(p,)`` or ``(n, p)``) as the layers."""
        views, start = [], 0
        for s in self.shape.layer_shapes():
            size = math.prod(s)
            views.append(flat[..., start : start + size].view(*flat.shape[:-1], *_column_shape(s)))
            start += size
        return views

    @staticmethod
    def he_init(shape: NetworkShape, seed: int) -> np.ndarray:
        r"""He initialisation: weights :math:`\mathcal N(0, 2/\text{fan-in})`, biases zero.

        Parameters
        ----------
        shape : NetworkShape
            Sizes.
        seed : int
            Seed of torch's generator (the same seed gives the same parameters).

        Returns
        -------
        numpy.ndarray, shape (p,)
            The parameters.
        """
        generator = torch.Generator().manual_seed(int(seed))
        parts = []
        for s in shape.layer_shapes():
            if len(s) == 1:
                parts.append(torch.zeros(s, dtype=DTYPE))
            else:
                std = math.sqrt(2.0 / s[1])
                parts.append(std * torch.randn(s, generator=generator, dtype=DTYPE))
        return torch.cat([p.reshape(-1) for p in parts]).numpy()

    @property
    def n_params(self) -> int:
        """Number of parameters :math:`p`."""
        return self.shape.n_params

    def parameters(self) -> np.ndarray:
        """A copy of :math:`\\hat\\theta` as a numpy array, shape ``(p,)``."""
        return self.theta.detach().numpy().copy()

    def set_parameters(self, theta: Any) -> None:
        """Overwrite :math:`\\theta` in place (the views and the numpy fast path follow).

        Parameters
        ----------
        theta : array_like or torch.Tensor, shape (p,)
            New parameters.
        """
        with torch.no_grad():
            self.theta.copy_(torch.as_tensor(theta, dtype=DTYPE))

    def value(self, x: Any) -> np.ndarray:
        """:math:`\\Phi(x, \\theta)` at one point or a batch, without a graph (numpy path).

        Parameters
        ----------
        x : array_like, shape (..., n_in)
            Inputs.

        Returns
        -------
        numpy.ndarray, shape (..., n_out)
            The outputs.
        """
        s = np.asarray(x, dtype=float) / self.input_scale
        out: np.ndarray = _forward(self._np_views, s, self.shape.blocks, self.cap, np.tanh)
        return out

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """:math:`\\Phi(x, \\theta)` in torch, with the graph to ``theta``.

        Parameters
        ----------
        x : torch.Tensor, shape (..., n_in)
            Inputs (float64).

        Returns
        -------
        torch.Tensor, shape (..., n_out)
            The outputs.
        """
        return _forward(self._views, x / self.input_scale, self.shape.blocks, self.cap, torch.tanh)

    def value_and_jacobian(self, x: Any) -> tuple[np.ndarray, torch.Tensor]:
        r""":math:`\Phi(x, \theta)` and :math:`\Phi'(x, \theta) = \partial\Phi/\partial\theta`.

        One forward and one reverse pass of torch's autograd give all ``n_out`` rows: the
        network is evaluated on ``n_out`` copies of its weights (the leaves of the graph,
        refreshed from ``theta`` at each call), and the vector-Jacobian product with the
        identity (output :math:`i` of copy :math:`i`) gives, as the gradient with respect to
        copy :math:`i`, row :math:`i` of :math:`\Phi'`. (A loop with one reverse pass per
        output gives the same rows, more slowly; ``make bench`` compares the two.)

        Parameters
        ----------
        x : array_like, shape (n_in,)
            One input.

        Returns
        -------
        phi : numpy.ndarray, shape (n_out,)
            :math:`\Phi`.
        jacobian : torch.Tensor, shape (n_out, p)
            :math:`\Phi'`, float64 (a new tensor at each call).
        """
        n = self.shape.n_out
        with torch.no_grad():
            self._copies.copy_(self.theta.expand(n, -1))
        point = torch.from_numpy(np.asarray(x, dtype=float) / self.input_scale).expand(n, -1)
        y = _forward(self._copy_views, point, self.shape.blocks, self.cap, torch.tanh)
        grads = torch.autograd.grad(y, self._copy_views, grad_outputs=self._identity)
        jacobian = torch.cat([g.reshape(n, -1) for g in grads], dim=1)
        return y[0].detach().numpy(), jacobian

    def lipschitz_bound(self) -> float:
        r"""A Lipschitz constant of :math:`x \mapsto \Phi(x, \theta)` from the weights.

        :math:`\|W_{B+1}\| \prod_{k=1}^{B} (1 + \|W_k\|)\,\|W_0\| / s` (spectral norms;
        :math:`|\tanh'| \le 1` and the saturation is 1-Lipschitz).

        Returns
        -------
        float
            The bound (output units per input unit).
        """
        with torch.no_grad():
            norms = [float(torch.linalg.matrix_norm(w, 2)) for w in self._views[0::2]]
        inner = math.prod(1.0 + n for n in norms[1:-1])
        return norms[-1] * inner * norms[0] / self.input_scale

    def output_bound(self) -> float:
        r"""A bound on :math:`\sup_x \|\Phi(x, \theta)\|` from the weights.

        :math:`\|h_B\| \le (B + 1)\sqrt{w}` because :math:`|\tanh| \le 1`, so
        :math:`\|\Phi\| \le \min\{c, \|W_{B+1}\|(B+1)\sqrt w + \|b_{B+1}\|\}`.

        Returns
        -------
        float
            The bound (output units).
        """
        with torch.no_grad():
            w_out = float(torch.linalg.matrix_norm(self._views[-2], 2))
            b_out = float(torch.linalg.vector_norm(self._views[-1]))
        hidden = (self.shape.blocks + 1) * math.sqrt(self.shape.hidden)
        return min(self.cap, w_out * hidden + b_out)


def finite_difference_jacobian(net: DNN, x: Any, step: float = 1e-6) -> np.ndarray:
    r"""Central differences of :math:`\Phi(x, \theta)` in every parameter (for tests).

    Parameters
    ----------
    net : DNN
        The network (its parameters are restored afterwards).
    x : array_like, shape (n_in,)
        The input.
    step : float, optional
        Difference step.

    Returns
    -------
    numpy.ndarray, shape (n_out, p)
        The approximate Jacobian.
    """
    theta = net.parameters()
    columns = []
    try:
        for i in range(theta.size):
            bumped = theta.copy()
            bumped[i] += step
            net.set_parameters(bumped)
            up = net.value(x)
            bumped[i] -= 2.0 * step
            net.set_parameters(bumped)
            columns.append((up - net.value(x)) / (2.0 * step))
    finally:
        net.set_parameters(theta)
    return np.stack(columns, axis=-1)


def estimator_contraction(k_x: float, k_f: float, h: float) -> float:
    r"""Norm :math:`a = \|M\|_2` of one Euler step of the estimator's error dynamics.

    With :math:`z = (\tilde x, \tilde f)` per coordinate, one substep of length :math:`h`
    maps :math:`z \mapsto M z + (0, \Delta f)` with

    .. math::

        M = \begin{pmatrix} 1 - h k_x & h \\ -h & 1 - h k_f \end{pmatrix},

    so :math:`\|z^+\| \le a\|z\| + \|\Delta f\|`. The estimator converges when :math:`a < 1`
    (for :math:`k_x = k_f = k`, :math:`a = \sqrt{(1 - hk)^2 + h^2}`).

    Parameters
    ----------
    k_x, k_f : float
        Estimator gains (1/s).
    h : float
        Substep (s).

    Returns
    -------
    float
        :math:`a`.
    """
    M = np.array([[1.0 - h * k_x, h], [-h, 1.0 - h * k_f]])
    return float(np.linalg.norm(M, 2))


class DerivativeEstimator:
    r"""The state-derivative estimator in its integrated form, stepped by explicit Euler.

    It estimates the unknown part :math:`f` of :math:`\dot x = f(x) + b` from measurements of
    :math:`x` alone (:math:`b` is the known part, :math:`g(x)u`). The state is
    :math:`\hat x` and the integral :math:`I = \int (k_f k_x + 1)\tilde x\,d\tau`, so that
    :math:`\hat f = \hat f_0 + k_f(\tilde x - \tilde x_0) + I`.

    Parameters
    ----------
    k_x, k_f : float
        Gains :math:`k_x, k_f > 0` (1/s).
    x0 : array_like, shape (n,)
        First measurement; :math:`\hat x(0) = x(0)`.
    f_hat0 : array_like, shape (n,), optional
        Initial estimate :math:`\hat f(0)` (default zero).
    """

    def __init__(self, k_x: float, k_f: float, x0: Any, f_hat0: Any = None) -> None:
        self.k_x = check_positive("k_x", k_x)
        self.k_f = check_positive("k_f", k_f)
        x = check_finite_array("x0", x0, (None,))
        self.x_hat = x.copy()
        self.x_tilde0 = np.zeros_like(x)
        self.f_hat0 = np.zeros_like(x) if f_hat0 is None else np.array(f_hat0, dtype=float)
        self.integral = np.zeros_like(x)

    def estimate(self, x: np.ndarray) -> np.ndarray:
        """:math:`\\hat f` at the measurement ``x``.

        Parameters
        ----------
        x : numpy.ndarray, shape (n,)
            Measured state.

        Returns
        -------
        numpy.ndarray, shape (n,)
            :math:`\\hat f`.
        """
        return self.f_hat0 + self.k_f * (x - self.x_hat - self.x_tilde0) + self.integral

    def update(self, x: np.ndarray, known: np.ndarray, h: float) -> None:
        """One Euler substep of length ``h`` from the measurement ``x``.

        Parameters
        ----------
        x : numpy.ndarray, shape (n,)
            Measured state at the start of the substep.
        known : numpy.ndarray, shape (n,)
            Known part :math:`b` of the derivative (:math:`g(x)u`), held over the substep.
        h : float
            Substep (s).
        """
        x_tilde = x - self.x_hat
        f_hat = self.f_hat0 + self.k_f * (x_tilde - self.x_tilde0) + self.integral
        self.x_hat = self.x_hat + h * (f_hat + known + self.k_x * x_tilde)
        self.integral = self.integral + h * (self.k_f * self.k_x + 1.0) * x_tilde

    def restart(self, x: np.ndarray, f_hat: np.ndarray) -> None:
        """Restart from the measurement ``x`` with the estimate ``f_hat`` (:math:`\tilde x = 0`).

        Used when feedback returns after a loss, with the last estimate before the loss (the
        frozen :math:`\\hat x` no longer matches the state).

        Parameters
        ----------
        x : numpy.ndarray, shape (n,)
            Current measurement.
        f_hat : numpy.ndarray, shape (n,)
            Estimate to restart from.
        """
        self.f_hat0 = np.array(f_hat, dtype=float)
        self.integral = np.zeros_like(self.integral)
        self.x_hat = np.array(x, dtype=float)
        self.x_tilde0 = np.zeros_like(self.x_hat)

    def set_gains(self, k_x: float, k_f: float, x: np.ndarray) -> None:
        """Change the gains while running, keeping :math:`\\hat f` continuous.

        Parameters
        ----------
        k_x, k_f : float
            New gains (> 0).
        x : numpy.ndarray, shape (n,)
            Current measurement.
        """
        f_hat = self.estimate(x)
        self.k_x = check_positive("k_x", k_x)
        self.k_f = check_positive("k_f", k_f)
        self.f_hat0 = f_hat
        self.integral = np.zeros_like(self.integral)
        self.x_tilde0 = x - self.x_hat


class EstimatorBound:
    r"""The bound :math:`\bar z \ge \|(\tilde x, \tilde f)\|` of the estimator, propagated.

    Over one control step of ``n_sub`` substeps of length :math:`h`, during which the state
    moves at speed at most :math:`v`, :math:`\|\Delta f\| \le h L_f v` per substep, so

    .. math::

        \bar z^+ = a^N \bar z + h L_f v\,\frac{1 - a^N}{1 - a},

    with :math:`a` from :func:`estimator_contraction`. Its floor, the value it settles at
    for a constant speed, is :math:`h L_f v/(1 - a) \approx L_f v / \min\{k_x, k_f\}`.

    Parameters
    ----------
    z0 : float
        Initial bound (>= 0), e.g. :math:`\bar f + \|\hat f(0)\|` at a start with
        :math:`\tilde x = 0`.
    """

    def __init__(self, z0: float) -> None:
        self.value = check_positive("z0", z0, allow_zero=True)

    def restart(self, z0: float) -> None:
        """Restart from ``z0`` (a drift was switched, feedback came back).

        Parameters
        ----------
        z0 : float
            New bound (>= 0).
        """
        self.value = check_positive("z0", z0, allow_zero=True)

    def propagate(
        self, a: float, substeps: int, h: float, lipschitz: float, speed: float
    ) -> float:
        """Advance the bound over one control step; return the new value.

        Parameters
        ----------
        a : float
            Contraction :math:`a < 1` of one substep.
        substeps : int
            Number of substeps :math:`N`.
        h : float
            Substep (s).
        lipschitz : float
            Lipschitz constant :math:`L_f` of the drift (1/s).
        speed : float
            Bound :math:`v` on :math:`\\|\\dot x\\|` during the step (m/s).

        Returns
        -------
        float
            :math:`\\bar z^+`.
        """
        aN = a**substeps
        self.value = aN * self.value + h * lipschitz * speed * (1.0 - aN) / (1.0 - a)
        return self.value

    @staticmethod
    def floor(a: float, h: float, lipschitz: float, speed: float) -> float:
        """The value the bound settles at, :math:`h L_f v/(1 - a)`.

        Parameters
        ----------
        a : float
            Contraction of one substep.
        h : float
            Substep (s).
        lipschitz : float
            :math:`L_f` (1/s).
        speed : float
            :math:`v` (m/s).

        Returns
        -------
        float
            The floor.
        """
        return h * lipschitz * speed / (1.0 - a)


def _small_factors(
    small: np.ndarray, shift: float, residual: Any, decay: float
) -> tuple[np.ndarray, np.ndarray]:
    r"""The small algebra of one :class:`LeastSquaresAdaptation` step (:math:`n` outputs).

    With ``small`` :math:`= [J; \theta]\,\Gamma\,[J; \theta]^\top` (its first ``n`` rows
    and columns are :math:`J K`, its last column holds :math:`J\Gamma\theta`), the matrix
    :math:`S = J K + \text{shift}\,I` is factored as :math:`L L^\top`. The step needs
    :math:`V^\top = L^{-1} K^\top` (so that :math:`V V^\top = K S^{-1} K^\top`) and, since
    :math:`K S^{-1} = V L^{-1}` and :math:`\Gamma_+\theta = (\Gamma\theta - V V^\top\theta)
    /\lambda` with :math:`V^\top\theta = L^{-1} J\Gamma\theta`,

    .. math::

        K S^{-1} r - \Delta t\,k_\theta\,\Gamma_+\theta
        = V\,L^{-1}\big(r + c\,J\Gamma\theta\big) - c\,\Gamma\theta,
        \qquad c = \Delta t\,k_\theta/\lambda.

    Both are linear in the rows :math:`[K^\top; (\Gamma\theta)^\top]`, which are computed
    once: this returns the matrix ``mix`` that maps them to
    :math:`[V^\top; (\Gamma\theta)^\top]`, and the weights of the right-hand side on
    :math:`[V^\top; (\Gamma\theta)^\top]`. Everything here is :math:`(n+1) \times (n+1)`.

    Parameters
    ----------
    small : numpy.ndarray, shape (n + 1, n + 1)
        :math:`[J; \theta]\,\Gamma\,[J; \theta]^\top`.
    shift : float
        :math:`\lambda / \Delta t > 0`.
    residual : array_like, shape (n,)
        :math:`r`.
    decay : float
        :math:`c = \Delta t\,k_\theta/\lambda \ge 0`.

    Returns
    -------
    mix : numpy.ndarray, shape (n + 1, n + 1)
        :math:`\operatorname{diag}(L^{-1}, 1)`.
    weights : numpy.ndarray, shape (n + 1,)
        :math:`[L^{-1}(r + c\,J\Gamma\theta);\ -c]`.

    Raises
    ------
    DefectError
        If :math:`S` is not positive definite (then :math:`\Gamma` was not).
    """
    n = small.shape[0] - 1
    S = small[:n, :n] + shift * np.eye(n)
    L, info = dpotrf(S, lower=1)  # LAPACK directly: these matrices are tiny, so calls dominate
    if info == 0:
        L_inv, info = dtrtri(L, lower=1)
    if info != 0:
        raise DefectError(f"the gain matrix Gamma is not positive definite: S = {S.tolist()}")
    mix = np.eye(n + 1)
    mix[:n, :n] = L_inv
    weights = np.empty(n + 1)
    weights[:n] = L_inv @ (np.asarray(residual, dtype=float) + decay * small[:n, n])
    weights[n] = -decay
    return mix, weights


class LeastSquaresAdaptation:
    r"""The least-squares law for :math:`\hat\theta` with the gain matrix :math:`\Gamma`.

    One control step of length :math:`\Delta t` with data :math:`J = \Phi'(x, \hat\theta)`
    (:math:`n \times p`) and residual :math:`r = \hat f - \Phi(x, \hat\theta)` is

    .. math::

        \Gamma^{-1}_+ = \lambda\,\Gamma^{-1} + \Delta t\,J^\top J, \qquad
        \lambda = 1 - \beta\,\Delta t, \qquad \beta = \beta_0\,(1 - \bar g/\kappa_0),

    the exact step of CBF Lab's :math:`\tfrac{d}{dt}\Gamma^{-1} = -\beta\Gamma^{-1} +
    \Phi'^\top\Phi'` over :math:`\Delta t` with the data held, written for :math:`\Gamma`
    itself (matrix inversion lemma, only the :math:`n \times n` matrix :math:`S` is solved):

    .. math::

        K = \Gamma J^\top, \quad S = \tfrac{\lambda}{\Delta t} I_n + J K, \quad
        \Gamma_+ = \tfrac1\lambda\big(\Gamma - K S^{-1} K^\top\big), \quad
        \hat\theta_+ = \operatorname{proj}\big(\hat\theta + K S^{-1} r
        - \Delta t\,k_\theta\,\Gamma_+\hat\theta\big),

    where :math:`K S^{-1} = \Delta t\,\Gamma_+ J^\top`: the data term uses the updated gain, so
    to first order a step never overshoots the data (:math:`J\,K S^{-1} r` is :math:`r` shrunk,
    never flipped; the true residual differs by the curvature of :math:`\Phi` in
    :math:`\theta` and can reverse with a very large gain).
    :math:`\bar g` is an upper bound of :math:`\|\Gamma\|_2` propagated as
    :math:`\bar g_+ = \bar g/\lambda` (since :math:`\Gamma_+ \preceq \Gamma/\lambda`), which
    is exact while some direction has never been excited; it stays at most :math:`\kappa_0`
    because :math:`\bar g/(1 - \beta_0\Delta t(1 - \bar g/\kappa_0)) \le \kappa_0` whenever
    :math:`\bar g \le \kappa_0`. The projection is the Euclidean one onto the ball
    :math:`\|\hat\theta\| \le \bar\theta`.

    Parameters
    ----------
    n_params : int
        :math:`p`.
    gain0 : float
        :math:`\Gamma(0) = \gamma_0 I` (> 0), the "learning rate".
    kappa0 : float
        Ceiling :math:`\kappa_0 > \gamma_0` of :math:`\|\Gamma\|`.
    beta0 : float
        Forgetting rate :math:`\beta_0 \ge 0` (1/s).
    k_theta : float
        Weight decay :math:`k_\theta \ge 0`.
    theta_max : float
        Projection radius :math:`\bar\theta > 0`.
    """

    def __init__(
        self,
        n_params: int,
        gain0: float,
        kappa0: float,
        beta0: float,
        k_theta: float,
        theta_max: float,
    ) -> None:
        self.n_params = check_int("n_params", n_params, 1)
        self.gamma_bound = 0.0
        self.configure(gain0, kappa0, beta0, k_theta, theta_max)
        self.reset_gain()

    def configure(
        self, gain0: float, kappa0: float, beta0: float, k_theta: float, theta_max: float
    ) -> None:
        """Set the knobs (validated); a lower ceiling shrinks :math:`\\Gamma` below it.

        Parameters
        ----------
        gain0, kappa0, beta0, k_theta, theta_max : float
            As for the constructor.
        """
        self.gain0 = check_positive("gain0", gain0)
        self.kappa0 = check_positive("kappa0", kappa0)
        if self.kappa0 <= self.gain0:
            raise InvalidParameterError(
                f"kappa0={kappa0!r} is out of range: must be > gain0 = {gain0!r}"
            )
        self.beta0 = check_positive("beta0", beta0, allow_zero=True)
        self.k_theta = check_positive("k_theta", k_theta, allow_zero=True)
        self.theta_max = check_positive("theta_max", theta_max)
        if self.gamma_bound > self.kappa0:
            with torch.no_grad():
                self.Gamma.mul_(self.kappa0 / self.gamma_bound)
            self.gamma_bound = self.kappa0

    def reset_gain(self) -> None:
        """:math:`\\Gamma = \\gamma_0 I` (a rebuild, or a new "learning rate")."""
        self.Gamma = self.gain0 * torch.eye(self.n_params, dtype=DTYPE)
        self.gamma_bound = self.gain0

    def forgetting(self) -> float:
        """The current forgetting factor :math:`\\beta = \\beta_0(1 - \\bar g/\\kappa_0)` (1/s)."""
        return self.beta0 * max(0.0, 1.0 - self.gamma_bound / self.kappa0)

    def step(self, theta: torch.Tensor, jacobian: torch.Tensor, residual: Any, dt: float) -> None:
        """One control step of the law; ``theta`` and :math:`\\Gamma` are updated in place.

        Parameters
        ----------
        theta : torch.Tensor, shape (p,)
            :math:`\\hat\\theta` (e.g. the ``theta`` of a :class:`DNN`), changed in place.
        jacobian : torch.Tensor, shape (n, p)
            :math:`J = \\Phi'(x, \\hat\\theta)`.
        residual : array_like, shape (n,)
            :math:`r = \\hat f - \\Phi(x, \\hat\\theta)`.
        dt : float
            Control step (s); :math:`\\beta_0\\Delta t < 1`.

        Notes
        -----
        The work of size :math:`p` is four torch products: :math:`[J; \\theta]\\Gamma` (the
        one pass that reads :math:`\\Gamma`), its product with :math:`[J; \\theta]^\\top`,
        the map to :math:`[V^\\top; (\\Gamma\\theta)^\\top]`, and the rank-:math:`n` update
        of :math:`\\Gamma` (the one pass that writes it), plus one matrix-vector product for
        :math:`\\hat\\theta`. The :math:`(n+1) \\times (n+1)` algebra between them
        (``_small_factors``) calls LAPACK directly: at these sizes the cost of a step is
        the number of calls, not arithmetic (``make bench`` times the parts).
        """
        lam = 1.0 - self.forgetting() * dt
        n = jacobian.shape[0]
        with torch.no_grad():
            rows = torch.cat([jacobian, theta.detach()[None]])  # [J; theta], (n + 1, p)
            # [K^T; (Gamma theta)^T] in one pass over Gamma (it is symmetric)
            both = rows @ self.Gamma
            small = (both @ rows.T).numpy()  # [[J K, J Gamma theta], [., theta^T Gamma theta]]
            mix, weights = _small_factors(small, lam / dt, residual, dt * self.k_theta / lam)
            Z = torch.from_numpy(mix) @ both  # [V^T; (Gamma theta)^T] with V V^T = K S^-1 K^T
            # Gamma_+ = (Gamma - V V^T) / lam in one pass: positive definite, symmetric to rounding
            self.Gamma.addmm_(Z[:n].T, Z[:n], beta=1.0 / lam, alpha=-1.0 / lam)
            self.gamma_bound = min(self.kappa0, self.gamma_bound / lam)
            # theta + K S^-1 r - dt k_theta Gamma_+ theta, one product with [V^T; (Gamma theta)^T]
            theta.addmv_(Z.T, torch.from_numpy(weights))
        self.project(theta)

    def project(self, theta: torch.Tensor) -> None:
        """Project ``theta`` onto the ball :math:`\\|\\theta\\| \\le \\bar\\theta` in place.

        Parameters
        ----------
        theta : torch.Tensor, shape (p,)
            Parameters.
        """
        with torch.no_grad():
            norm = float(torch.linalg.vector_norm(theta))
            if norm > self.theta_max:
                theta.mul_(self.theta_max / norm)

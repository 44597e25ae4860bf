"""Soft-DTW (Cuturi & Blondel 2017) with its expected alignment and Hessian-vector products.

For a batch of cost matrices ``D`` of shape ``(batch, m, n)`` (``D[b, i, j]`` the cost of
matching point ``i`` of one sequence with point ``j`` of the other), soft-DTW is

    R[i, j] = D[i, j] + softmin_gamma(R[i-1, j], R[i, j-1], R[i-1, j-1]),
    value   = R[m-1, n-1],   softmin_gamma(a) = -gamma * log(sum(exp(-a / gamma))),

i.e. ``-gamma * log(sum over alignment paths A of exp(-<A, D> / gamma))`` (paper eq. 14). Its
gradient with respect to ``D`` is the expected alignment ``E`` (the probability of every cell
under the Gibbs distribution over paths), and the gradient of any ``<E, Z>`` is the Hessian of
the value applied to ``Z`` (Mensch & Blondel 2018, "Differentiable Dynamic Programming").

The forward pass stores the soft-min probabilities ``P[i, j, k]`` (which predecessor ``k`` --
up, left or diagonal -- the cell ``(i, j)`` comes from), so the backward pass (``E``) and the
Hessian-vector product need no ``exp``. Two backends compute the same quantities:

* ``numba``: a compiled CPU kernel, parallel over the batch (``prange``);
* ``torch``: anti-diagonal sweeps in torch, vectorised over the batch and along each diagonal
  of a skewed copy of ``D``; it runs on any device (the CUDA path) and on CPU tensors.

``backend="auto"`` picks numba for CPU tensors and torch otherwise. Everything is exposed
through one autograd function, :func:`soft_dtw_alignment`, whose two outputs (value and ``E``)
are both differentiable, so DILATE's temporal term ``<E, Omega>`` trains by ordinary autograd.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numba
import numpy as np
import torch

from lfdkit.learners.gan import softdtw_numba

Backend = Literal["auto", "numba", "torch"]

#: Indices of the three predecessors of a cell in the probability arrays.
UP, LEFT, DIAG = 0, 1, 2


# ------------------------------------------------------------------------------------------------
# numba backend (CPU): see softdtw_numba for the layout


@dataclass(frozen=True)
class _NumbaState:
    P: np.ndarray  # skewed soft-min probabilities, per chunk
    E: np.ndarray  # skewed expected alignment, per chunk
    lanes: int
    transposed: bool  # the kernels ran on D^T (they want m <= n)


def _to_kernel_layout(X: torch.Tensor, transposed: bool) -> np.ndarray:
    """``(batch, m, n)`` tensor -> contiguous array, ``(batch, n, m)`` if ``transposed``."""
    X = X.detach()
    if transposed:
        X = X.transpose(1, 2)
    return np.ascontiguousarray(X.cpu().numpy())


def _from_kernel_layout(X: np.ndarray, like: torch.Tensor, transposed: bool) -> torch.Tensor:
    out = torch.from_numpy(X)
    if transposed:
        out = out.transpose(1, 2)
    return out.to(device=like.device, dtype=like.dtype)


def _numba_soft_dtw(
    D: torch.Tensor, gamma: float, with_alignment: bool
) -> tuple[torch.Tensor, torch.Tensor, _NumbaState]:
    transposed = D.shape[1] > D.shape[2]
    cost = _to_kernel_layout(D, transposed)
    lanes = softdtw_numba.chunk_lanes(cost.shape[0], numba.get_num_threads())
    value, P, E_skewed, E = softdtw_numba.forward(cost, gamma, lanes, with_alignment)
    value_t = torch.from_numpy(value).to(device=D.device, dtype=D.dtype)
    E_t = _from_kernel_layout(E, D, transposed) if with_alignment else D.new_zeros(0, 0, 0)
    return value_t, E_t, _NumbaState(P, E_skewed, lanes, transposed)


def _numba_hvp(state: _NumbaState, E: torch.Tensor, Z: torch.Tensor, gamma: float) -> torch.Tensor:
    direction = _to_kernel_layout(Z, state.transposed)
    dE = softdtw_numba.hvp(state.P, state.E, direction, gamma, state.lanes)
    return _from_kernel_layout(dE, E, state.transposed)


# ------------------------------------------------------------------------------------------------
# torch backend: anti-diagonal sweeps over a skewed, padded layout
#
# Cell (i, j) of an (m, n) matrix lives at row t = i + j + 2, column w = i + 1 of a
# (m + n + 3, m + 2) array. Row t holds one anti-diagonal, so the three predecessors of the
# whole diagonal are slices of rows t-1 and t-2 and its successors slices of rows t+1 and t+2;
# rows 0, 1, m+n+1, m+n+2 and columns 0, m+1 are padding.


@dataclass(frozen=True)
class _Skew:
    """Index maps between the ``(m, n)`` layout and the skewed layout, for one shape."""

    m: int
    n: int
    to_skew: torch.Tensor  # (rows*cols,) flat (i*n + j) index of each skewed cell (0 if padding)
    valid: torch.Tensor  # (rows, cols) True where a skewed cell is a real cell
    from_skew: torch.Tensor  # (m*n,) flat skewed index of each cell

    @property
    def rows(self) -> int:
        return self.m + self.n + 3

    @property
    def cols(self) -> int:
        return self.m + 2

    @staticmethod
    def build(m: int, n: int, device: torch.device) -> _Skew:
        t = torch.arange(m + n + 3, device=device)[:, None]
        w = torch.arange(m + 2, device=device)[None, :]
        i = w - 1
        j = t - 2 - i
        valid = (i >= 0) & (i < m) & (j >= 0) & (j < n)
        to_skew = torch.where(valid, i * n + j, 0).reshape(-1)
        ii, jj = torch.meshgrid(
            torch.arange(m, device=device), torch.arange(n, device=device), indexing="ij"
        )
        from_skew = ((ii + jj + 2) * (m + 2) + ii + 1).reshape(-1)
        return _Skew(m, n, to_skew, valid, from_skew)

    def skew(self, X: torch.Tensor, fill: float) -> torch.Tensor:
        """``(batch, m, n)`` -> ``(batch, rows, cols)`` with ``fill`` in the padding."""
        out = X.reshape(X.shape[0], -1)[:, self.to_skew].reshape(-1, self.rows, self.cols)
        return out.masked_fill(~self.valid, fill)

    def unskew(self, S: torch.Tensor) -> torch.Tensor:
        """``(batch, rows, cols)`` -> ``(batch, m, n)``."""
        return S.reshape(S.shape[0], -1)[:, self.from_skew].reshape(-1, self.m, self.n)


_SKEWS: dict[tuple[int, int, str], _Skew] = {}


def _skew_for(m: int, n: int, device: torch.device) -> _Skew:
    key = (m, n, str(device))
    if key not in _SKEWS:
        _SKEWS[key] = _Skew.build(m, n, device)
    return _SKEWS[key]


def _torch_soft_dtw(
    D: torch.Tensor, gamma: float, with_alignment: bool
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    batch, m, n = D.shape
    sk = _skew_for(m, n, D.device)
    cost = sk.skew(D.detach(), float("inf"))
    R = torch.full_like(cost, float("inf"))
    R[:, 0, 0] = 0.0
    P = torch.zeros(batch, sk.rows, sk.cols, 3, dtype=D.dtype, device=D.device)
    for t in range(2, m + n + 1):
        preds = torch.stack((R[:, t - 1, 0:m], R[:, t - 1, 1 : m + 1], R[:, t - 2, 0:m]), dim=-1)
        low = preds.amin(dim=-1, keepdim=True)
        low = torch.where(torch.isfinite(low), low, torch.zeros_like(low))
        weights = torch.exp((low - preds) / gamma)
        total = weights.sum(dim=-1, keepdim=True)
        # Padding cells have infinite cost, so their R stays infinite; their P (0/0) is masked.
        R[:, t, 1 : m + 1] = cost[:, t, 1 : m + 1] + (low - gamma * torch.log(total)).squeeze(-1)
        P[:, t, 1 : m + 1] = torch.where(sk.valid[t, 1 : m + 1, None], weights / total, 0.0)
    value = R[:, m + n, m].clone()
    if not with_alignment:
        return value, D.new_zeros(0, 0, 0), P
    Es = torch.zeros_like(cost)
    Es[:, m + n, m] = 1.0
    for t in range(m + n - 1, 1, -1):
        Es[:, t, 1 : m + 1] = (
            Es[:, t + 1, 2 : m + 2] * P[:, t + 1, 2 : m + 2, UP]
            + Es[:, t + 1, 1 : m + 1] * P[:, t + 1, 1 : m + 1, LEFT]
            + Es[:, t + 2, 2 : m + 2] * P[:, t + 2, 2 : m + 2, DIAG]
        )
    return value, sk.unskew(Es), P


def _torch_hvp(P: torch.Tensor, E: torch.Tensor, Z: torch.Tensor, gamma: float) -> torch.Tensor:
    batch, m, n = E.shape
    sk = _skew_for(m, n, E.device)
    Es = sk.skew(E.detach().to(P.dtype), 0.0)
    Zs = sk.skew(Z.detach().to(P.dtype), 0.0)
    dR = torch.zeros_like(Zs)
    for t in range(2, m + n + 1):
        p = P[:, t, 1 : m + 1]
        dR[:, t, 1 : m + 1] = (
            Zs[:, t, 1 : m + 1]
            + p[..., UP] * dR[:, t - 1, 0:m]
            + p[..., LEFT] * dR[:, t - 1, 1 : m + 1]
            + p[..., DIAG] * dR[:, t - 2, 0:m]
        )
    Q = dR - Zs  # P-weighted mean of the predecessors' dR, per cell
    dE = torch.zeros_like(Zs)
    for t in range(m + n - 1, 1, -1):
        here = dR[:, t, 1 : m + 1]
        total = torch.zeros_like(here)
        for dt, lo, k in ((1, 2, UP), (1, 1, LEFT), (2, 2, DIAG)):
            rows = slice(lo, lo + m)
            succ_p = P[:, t + dt, rows, k]
            total = total + succ_p * (
                dE[:, t + dt, rows] - Es[:, t + dt, rows] / gamma * (here - Q[:, t + dt, rows])
            )
        dE[:, t, 1 : m + 1] = torch.where(sk.valid[t, 1 : m + 1], total, 0.0)
    return sk.unskew(dE).to(E.dtype)


# ------------------------------------------------------------------------------------------------
# autograd


def _resolve(backend: Backend, D: torch.Tensor) -> str:
    if backend == "auto":
        return "numba" if D.device.type == "cpu" else "torch"
    if backend not in ("numba", "torch"):
        raise ValueError(f"soft-DTW backend must be 'auto', 'numba' or 'torch', not {backend!r}")
    return backend


class _SoftDTW(torch.autograd.Function):
    """``D (batch, m, n) -> (value (batch,), E (batch, m, n))``; both outputs differentiable."""

    @staticmethod
    def forward(ctx, D: torch.Tensor, gamma: float, backend: str):  # type: ignore[override]
        kernel = _numba_soft_dtw if backend == "numba" else _torch_soft_dtw
        value, E, state = kernel(D, gamma, True)
        ctx.gamma, ctx.backend, ctx.state = gamma, backend, state
        ctx.save_for_backward(E)
        ctx.set_materialize_grads(False)
        return value, E

    @staticmethod
    @torch.autograd.function.once_differentiable
    def backward(ctx, grad_value: torch.Tensor, grad_alignment: torch.Tensor):  # type: ignore[override]
        (E,) = ctx.saved_tensors
        grad = torch.zeros_like(E) if grad_value is None else grad_value.reshape(-1, 1, 1) * E
        if grad_alignment is not None:
            hvp = _numba_hvp if ctx.backend == "numba" else _torch_hvp
            grad = grad + hvp(ctx.state, E, grad_alignment, ctx.gamma)
        return grad, None, None


def soft_dtw_alignment(
    D: torch.Tensor, gamma: float = 1.0, backend: Backend = "auto"
) -> tuple[torch.Tensor, torch.Tensor]:
    """Soft-DTW values and expected alignments of a batch of cost matrices.

    Args:
        D: ``(batch, m, n)`` costs (any float dtype, any device); gradients flow back to it.
        gamma: soft-min smoothing, > 0 (-> 0: hard DTW).
        backend: ``"numba"`` (CPU kernel), ``"torch"`` (anti-diagonal sweeps, any device) or
            ``"auto"`` (numba on CPU, torch elsewhere).

    Returns:
        ``value`` ``(batch,)`` and ``E`` ``(batch, m, n)`` (= d value / d D, rows and columns of
        each path probability summing along the path). The gradient of a loss through ``E`` is a
        Hessian-vector product, so terms like ``<E, Omega>`` train by autograd.
    """
    _check_input(D, gamma)
    value, E = _SoftDTW.apply(D, float(gamma), _resolve(backend, D))
    return value, E


def soft_dtw(D: torch.Tensor, gamma: float = 1.0, backend: Backend = "auto") -> torch.Tensor:
    """Soft-DTW values ``(batch,)`` of cost matrices ``D`` ``(batch, m, n)``; see
    :func:`soft_dtw_alignment`. Without a gradient to compute, the alignment is skipped."""
    if D.requires_grad and torch.is_grad_enabled():
        return soft_dtw_alignment(D, gamma, backend)[0]
    _check_input(D, gamma)
    kernel = _numba_soft_dtw if _resolve(backend, D) == "numba" else _torch_soft_dtw
    return kernel(D, float(gamma), False)[0]


def _check_input(D: torch.Tensor, gamma: float) -> None:
    if D.ndim != 3:
        raise ValueError(f"soft-DTW expects costs of shape (batch, m, n), got {tuple(D.shape)}")
    if not gamma > 0:
        raise ValueError(f"soft-DTW gamma must be > 0, got {gamma}")


def squared_euclidean_cost(x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """Pairwise squared Euclidean distances ``(batch, m, n)`` between the points of ``x``
    ``(batch, m, n_dims)`` and ``y`` ``(batch, n, n_dims)``, differentiable in both.

    Computed as ``|x|^2 + |y|^2 - 2 x.y`` (one batched matrix product, no ``(batch, m, n,
    n_dims)`` temporary); rounding can leave values of about ``-1e-7 |x|^2`` in float32 where
    two points coincide, which soft-DTW does not mind.
    """
    if x.ndim != 3 or y.ndim != 3 or x.shape[0] != y.shape[0] or x.shape[2] != y.shape[2]:
        raise ValueError(
            f"expected x (batch, m, d) and y (batch, n, d), got {tuple(x.shape)} and "
            f"{tuple(y.shape)}"
        )
    x_sq = x.pow(2).sum(dim=-1)
    y_sq = y.pow(2).sum(dim=-1)
    return torch.baddbmm(x_sq[:, :, None] + y_sq[:, None, :], x, y.transpose(1, 2), alpha=-2.0)

"""The generator and discriminator: two MLPs with a symmetric structure (paper section 3.3).

The generator maps a class condition (one-hot over the learnt labels: the paper's "one cell"
when there is a single class) and an optional latent vector to a whole trajectory
``(n_points, n_dims)``; the discriminator maps a whole trajectory and the same condition to one
logit (real vs generated). Both have ``depth`` hidden layers of ``width`` units.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from torch import nn

#: Negative slope of the hidden layers' LeakyReLU.
SLOPE = 0.2


def mlp(n_in: int, n_out: int, width: int, depth: int, slope: float = SLOPE) -> nn.Sequential:
    """``depth`` hidden layers of ``width`` LeakyReLU units between ``n_in`` and ``n_out``."""
    layers: list[nn.Module] = []
    size = n_in
    for _ in range(depth):
        layers += [nn.Linear(size, width), nn.LeakyReLU(slope)]
        size = width
    layers.append(nn.Linear(size, n_out))
    return nn.Sequential(*layers)


#: Default standard deviation of the Gaussian about each code of the ``mixture`` latent
#: distribution (the ``mixture_noise`` parameter).
MIXTURE_NOISE = 0.075


def latent_codes(
    n: int,
    latent_dim: int,
    kind: str,
    device: torch.device,
    every: int = 0,
    noise: float = MIXTURE_NOISE,
) -> torch.Tensor:
    """``(n, latent_dim)`` latent vectors from torch's global random state.

    ``gaussian``: standard normal. ``mixture``: one of ``latent_dim`` unit vectors, uniformly,
    plus normal noise of standard deviation ``noise``: a few well separated clusters, which a
    generator can map onto separate paths with no latent mass left between them (a Gaussian's
    mass is connected, so some of it always maps between the paths). With ``every`` > 0 the
    mixture's codes are stratified: each run of ``every`` consecutive vectors takes
    ``every`` different codes (all of them when ``every`` is ``latent_dim``) from a random one on.
    """
    z = torch.randn(n, latent_dim, device=device)
    if kind == "gaussian" or latent_dim == 0:
        return z
    if every > 0:
        if n % every:
            raise ValueError(f"{n} latent vectors do not split into runs of {every}")
        start = torch.randint(latent_dim, (n // every, 1), device=device)
        codes = ((start + torch.arange(every, device=device)) % latent_dim).flatten()
    else:
        codes = torch.randint(latent_dim, (n,), device=device)
    return torch.nn.functional.one_hot(codes, latent_dim).to(z.dtype) + noise * z


def sample_latent(
    rng: np.random.Generator,
    n: int,
    latent_dim: int,
    kind: str,
    temperature: float = 1.0,
    noise: float = MIXTURE_NOISE,
) -> np.ndarray:
    """:func:`latent_codes` in numpy, from ``rng``, with the noise scaled by ``temperature``
    (the truncation trick: below 1 the draws keep closer to where training put most of its
    latent mass; 0 gives the bare codes, or all zeros for ``gaussian``)."""
    z = temperature * rng.standard_normal((n, latent_dim))
    if kind == "gaussian" or latent_dim == 0:
        return z
    return np.eye(latent_dim)[rng.integers(latent_dim, size=n)] + noise * z


#: The generator's output layer starts with weights this much smaller than PyTorch's default:
#: the first trajectories are then nearly constant, not white noise (whose jerk would swamp
#: every other term of the loss), and the losses shape them from there.
OUTPUT_INIT_SCALE = 1e-2


class Generator(nn.Module):
    """``(condition (batch, n_classes), z (batch, latent_dim)) -> (batch, n_points, n_dims)``.

    The output is the MLP's plus ``condition @ template``: with a template (each class's mean
    training trajectory, see :meth:`set_template`) the MLP learns the deviations from it, so
    training starts at the demonstrations' mean shape and timing instead of at a point. The
    template is a buffer (saved with the weights, not trained); all zeros, the generator is the
    paper's plain MLP.
    """

    def __init__(
        self, n_classes: int, latent_dim: int, n_points: int, n_dims: int, width: int, depth: int
    ) -> None:
        super().__init__()
        self.n_points, self.n_dims, self.latent_dim = n_points, n_dims, latent_dim
        self.net = mlp(n_classes + latent_dim, n_points * n_dims, width, depth)
        self.template: torch.Tensor
        self.register_buffer("template", torch.zeros(n_classes, n_points * n_dims))
        output: Any = self.net[-1]  # the last Linear
        with torch.no_grad():
            output.weight.mul_(OUTPUT_INIT_SCALE)
            output.bias.zero_()

    def set_template(self, template: torch.Tensor) -> None:
        """Set the per-class trajectories ``(n_classes, n_points, n_dims)`` added to the output."""
        self.template.copy_(template.reshape(self.template.shape))

    def forward(self, condition: torch.Tensor, z: torch.Tensor | None = None) -> torch.Tensor:
        inputs = condition if z is None or self.latent_dim == 0 else torch.cat([condition, z], 1)
        output = self.net(inputs) + condition @ self.template
        return output.view(-1, self.n_points, self.n_dims)


class Discriminator(nn.Module):
    """``(trajectory (batch, n_points, n_dims), condition (batch, n_classes)) -> logit (batch,)``."""

    def __init__(self, n_classes: int, n_points: int, n_dims: int, width: int, depth: int) -> None:
        super().__init__()
        self.net = mlp(n_points * n_dims + n_classes, 1, width, depth)

    def forward(self, trajectory: torch.Tensor, condition: torch.Tensor) -> torch.Tensor:
        flat = trajectory.reshape(trajectory.shape[0], -1)
        return self.net(torch.cat([flat, condition], dim=1)).squeeze(1)


class NumpyGenerator:
    """A copy of a :class:`Generator`'s weights in float64 numpy, for generation without
    torch: one trajectory is a few small matrix products, run on the calling thread (torch's
    intra-op thread pool makes a single call 10x slower when other processes load the cores).

    The first layer's weights are split into the class columns and the latent columns, so a
    one-hot condition costs a column lookup instead of a product; the learner's normalisation
    (``positions * scale + centre``) is folded into the output layer and the template.
    """

    def __init__(
        self, generator: Generator, n_classes: int, scale: float, centre: np.ndarray
    ) -> None:
        linears = [m for m in generator.net if isinstance(m, nn.Linear)]
        weights = [m.weight.detach().cpu().double().numpy().copy() for m in linears]
        self.biases = [m.bias.detach().cpu().double().numpy().copy() for m in linears]
        self.class_columns = weights[0][:, :n_classes].T.copy()  # (n_classes, width)
        self.latent_columns = weights[0][:, n_classes:].T.copy()  # (latent_dim, width)
        self.weights = [w.T.copy() for w in weights[1:]]  # (in, out) for row vectors
        self.weights[-1] *= scale
        self.biases[-1] = self.biases[-1] * scale
        offset = np.tile(np.asarray(centre, dtype=float), generator.n_points)
        template = generator.template.detach().cpu().double().numpy()
        self.template = template * scale + offset  # (n_classes, n_points * n_dims)
        self.n_points, self.n_dims = generator.n_points, generator.n_dims
        self.latent_dim = generator.latent_dim
        self.shape = (self.n_points, self.n_dims)
        self._at_zero: dict[int, np.ndarray] = {}

    def at_zero(self, index: int) -> np.ndarray:
        """``(n_points, n_dims)`` trajectory of class ``index`` at latent vector 0 (what
        ``generate`` returns): a function of the class alone, so computed once per class for
        these weights and kept read-only."""
        if index not in self._at_zero:
            made = self(index, np.zeros((1, self.latent_dim)))[0]
            made.flags.writeable = False
            self._at_zero[index] = made
        return self._at_zero[index]

    def __call__(self, index: int, z: np.ndarray) -> np.ndarray:
        """``(n, n_points, n_dims)`` trajectories of class ``index`` for latent vectors ``z``
        ``(n, latent_dim)``, in the learner's input space."""
        hidden = self.class_columns[index] + self.biases[0]
        if self.latent_dim:
            hidden = hidden + z @ self.latent_columns
        else:  # one row broadcast, not copied, for a single trajectory
            hidden = hidden[None] if len(z) == 1 else np.tile(hidden, (len(z), 1))
        for weight, bias in zip(self.weights, self.biases[1:], strict=True):
            activated = np.maximum(hidden, SLOPE * hidden)  # leaky ReLU (0 < SLOPE < 1)
            hidden = _product(activated, weight)
            hidden += bias
        return (hidden + self.template[index]).reshape(len(z), self.n_points, self.n_dims)


def _product(rows: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """``rows @ matrix``; for one row by einsum, which runs on the calling thread: BLAS's
    threaded matrix-vector product waits a whole scheduler slice (8 ms) for its second thread
    when other processes keep the cores busy, einsum takes the same 0.01 ms either way."""
    if len(rows) == 1:
        return np.einsum("ri,io->ro", rows, matrix)
    return rows @ matrix

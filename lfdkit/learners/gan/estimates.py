"""What ``generate()`` returns: one trajectory computed from the trained generator's samples.

The GAN learns a distribution of trajectories; :meth:`GanLearner.generate` returns one summary
of it (``estimate``), computed once per class from ``estimate_draws`` samples at temperature 1
with a fixed seed, so it is repeatable and costs nothing per call:

* ``mean``: their pointwise mean, an estimate of the expected trajectory ``E_z[G(c, z)]``;
* ``mode``: :func:`densest_mean`, the mean of the samples near the densest region of the
  distribution (mean shift), i.e. one path of a class the generator draws along several;
* ``zero``: the generator at latent vector 0 (no samples).

Neither is tied to the training data: each is whatever the generator learnt.
"""

from __future__ import annotations

import numpy as np

#: Mean shift uses a Gaussian kernel whose width is the median distance from a sample to its
#: nearest this fraction of the samples: a neighbourhood, not the whole cloud, so a class drawn
#: along several paths is summarised by one of them.
NEIGHBOURHOOD = 0.1
#: Mean-shift iterations at most, and the relative step that counts as converged.
MAX_ITERATIONS, TOLERANCE = 200, 1e-9


def densest_mean(samples: np.ndarray) -> np.ndarray:
    """The mode of ``samples`` ``(n, n_points, n_dims)`` found by mean shift: start at the
    sample of highest kernel density, then move to the kernel-weighted mean of the samples
    until it stops moving. Distances are root mean squared pointwise distances; the kernel's
    width follows :data:`NEIGHBOURHOOD`. For samples of one path this is near their mean; for
    several paths, near the mean of the most populated one."""
    n = len(samples)
    flat = samples.reshape(n, -1)
    n_points = samples.shape[1]
    squared = (
        np.maximum(
            np.sum(flat**2, 1)[:, None] + np.sum(flat**2, 1)[None] - 2.0 * flat @ flat.T, 0.0
        )
        / n_points
    )
    k = max(1, min(n - 1, round(NEIGHBOURHOOD * n)))
    width2 = float(np.median(np.partition(squared, k, axis=1)[:, k]))
    if not width2 > 0:  # every sample the same
        return samples[0].copy()
    density = np.exp(-0.5 * squared / width2).sum(axis=1)
    centre = flat[int(np.argmax(density))]
    for _ in range(MAX_ITERATIONS):
        distance2 = np.sum((flat - centre) ** 2, axis=1) / n_points
        weights = np.exp(-0.5 * (distance2 - distance2.min()) / width2)
        moved = weights @ flat / weights.sum()
        step = np.linalg.norm(moved - centre)
        centre = moved
        if step <= TOLERANCE * (np.linalg.norm(centre) + 1e-300):
            break
    return centre.reshape(samples.shape[1:])

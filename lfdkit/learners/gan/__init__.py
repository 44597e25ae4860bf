"""The paper's GAN learner (section 3.3, eq. 13-17), registered as ``gan``.

* :mod:`~lfdkit.learners.gan.softdtw`: soft-DTW with expected alignments and Hessian-vector
  products (numba kernel on CPU, anti-diagonal torch sweeps on any device);
* :mod:`~lfdkit.learners.gan.dilate`: DILATE (shape + temporal) and the jerk penalty;
* :mod:`~lfdkit.learners.gan.networks`: the symmetric MLP generator and discriminator;
* :mod:`~lfdkit.learners.gan.training`: the training loop, early stopping, divergence guard;
* :mod:`~lfdkit.learners.gan.learner`: the :class:`GanLearner` plugin.

Importing this package does not import torch or numba; fitting or loading a learner does.
"""

from lfdkit.learners.gan.learner import GanLearner

__all__ = ["GanLearner"]

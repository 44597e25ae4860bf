"""GMR baseline from the ``gmr`` library: a Gaussian mixture over (time, position).

One mixture per label, fitted by expectation-maximisation on samples ``[phase, x, y(, z)]`` of
every training demonstration (phase: normalised time in ``[0, 1]``); ``generate`` returns the
conditional mean of the position given the phase (Gaussian mixture regression).

BLAS threads: gmr multiplies many small matrices, which runs 15-50x slower with several OpenBLAS
threads on a 2-core machine than with one (EM in ``fit``; regression in ``generate``: 230 ms
against 7 ms for 1000 points). Both therefore run under
``threadpoolctl.threadpool_limits(blas_threads)`` (default 1).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfdkit.errors import ConfigError
from lfdkit.learners.per_label import PerLabelLearner
from lfdkit.registry import LEARNERS
from lfdkit.types import DemoSet


def _gmm_class() -> Any:
    try:
        from gmr import GMM
    except ImportError as err:
        raise ConfigError("the GMR baseline needs gmr: pip install 'lfdkit[baselines]'") from err
    return GMM


@LEARNERS.register("gmr")
class GmrLearner(PerLabelLearner):
    """Gaussian mixture regression of position on phase.

    Args:
        n_components: Gaussians in the mixture.
        max_samples_per_demo: each demonstration is subsampled evenly to at most this many
            points before EM (EM cost grows linearly with the samples).
        n_iter: EM iterations at most.
        seed: seed of the k-means++ initialisation.
        blas_threads: BLAS threads during EM (see the module docstring).
    """

    library = "gmr"
    state_keys = ("priors", "means", "covariances")
    architecture = ("n_components",)

    def __init__(
        self,
        n_components: int = 15,
        max_samples_per_demo: int = 250,
        n_iter: int = 100,
        seed: int = 0,
        blas_threads: int = 1,
    ) -> None:
        super().__init__()
        for key, value, low in (
            ("n_components", n_components, 1),
            ("max_samples_per_demo", max_samples_per_demo, 2),
            ("n_iter", n_iter, 1),
            ("blas_threads", blas_threads, 1),
        ):
            if value < low:
                raise ConfigError(f"learner 'gmr': {key} must be >= {low}, got {value}")
        self.n_components = n_components
        self.max_samples_per_demo = max_samples_per_demo
        self.n_iter = n_iter
        self.seed = seed
        self.blas_threads = blas_threads

    def params(self) -> dict[str, Any]:
        return {
            "n_components": self.n_components,
            "max_samples_per_demo": self.max_samples_per_demo,
            "n_iter": self.n_iter,
            "seed": self.seed,
            "blas_threads": self.blas_threads,
        }

    def _samples(self, demos: DemoSet) -> np.ndarray:
        """``(n_samples, 1 + n_dims)`` rows ``[phase, position]`` from every demonstration."""
        rows = []
        for demo in demos:
            keep = np.unique(np.linspace(0, demo.n_points - 1, self.max_samples_per_demo).round())
            keep = keep.astype(int)
            phase = (demo.times[keep] - demo.times[0]) / (demo.times[-1] - demo.times[0])
            rows.append(np.c_[phase, demo.positions[keep]])
        return np.concatenate(rows)

    def _blas_limit(self) -> Any:
        from threadpoolctl import threadpool_limits

        return threadpool_limits(limits=self.blas_threads)

    def _fit_label(self, demos: DemoSet) -> dict[str, np.ndarray]:
        samples = self._samples(demos)
        if len(samples) < self.n_components:
            raise ConfigError(
                f"learner 'gmr': {self.n_components} components need at least as many samples, "
                f"got {len(samples)}; lower n_components"
            )
        gmm = _gmm_class()(self.n_components, random_state=self.seed)
        with self._blas_limit():
            gmm.from_samples(samples, n_iter=self.n_iter, init_params="kmeans++")
        return {"priors": gmm.priors, "means": gmm.means, "covariances": gmm.covariances}

    def _generate_label(self, state: dict[str, np.ndarray], n_points: int) -> np.ndarray:
        gmm = _gmm_class()(
            len(state["priors"]),
            priors=state["priors"],
            means=state["means"],
            covariances=state["covariances"],
            random_state=self.seed,
        )
        with self._blas_limit():
            return gmm.predict(np.array([0]), np.linspace(0.0, 1.0, n_points)[:, None])

    def report(self) -> dict[str, Any]:
        return {**super().report(), "n_components": self.n_components}

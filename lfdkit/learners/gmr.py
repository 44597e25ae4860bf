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

from dataclasses import dataclass
from typing import Any

import numpy as np

from lfdkit.errors import ConfigError
from lfdkit.learners.base import LearnerConfig
from lfdkit.learners.per_label import PerLabelLearner
from lfdkit.registry import LEARNERS
from lfdkit.schema import param
from lfdkit.types import DemoSet


def _gmm_class() -> Any:
    try:
        from gmr import GMM
    except ImportError as err:
        raise ConfigError("the GMR baseline needs gmr: pip install 'lfdkit[baselines]'") from err
    return GMM


@dataclass(frozen=True)
class GmrConfig(LearnerConfig):
    n_components: int = param(15, "Gaussians in the mixture", ge=1)
    max_samples_per_demo: int = param(
        250,
        "each demonstration is subsampled evenly to at most this many points before EM (its "
        "cost grows linearly with the samples)",
        ge=2,
    )
    n_iter: int = param(100, "EM iterations at most", ge=1)
    seed: int = param(0, "seed of the k-means++ initialisation")
    blas_threads: int = param(1, "BLAS threads during EM (see the module docstring)", ge=1)


@LEARNERS.register("gmr", GmrConfig)
class GmrLearner(PerLabelLearner):
    """Gaussian mixture regression of position on phase (parameters: :class:`GmrConfig`)."""

    config: GmrConfig

    library = "gmr"
    state_keys = ("priors", "means", "covariances")
    architecture = ("n_components",)

    def _samples(self, demos: DemoSet) -> np.ndarray:
        """``(n_samples, 1 + n_dims)`` rows ``[phase, position]`` from every demonstration."""
        rows = []
        for demo in demos:
            keep = np.unique(
                np.linspace(0, demo.n_points - 1, self.config.max_samples_per_demo).round()
            )
            keep = keep.astype(int)
            phase = (demo.times[keep] - demo.times[0]) / (demo.times[-1] - demo.times[0])
            rows.append(np.c_[phase, demo.positions[keep]])
        return np.concatenate(rows)

    def _blas_limit(self) -> Any:
        from threadpoolctl import threadpool_limits

        return threadpool_limits(limits=self.config.blas_threads)

    def _fit_label(self, demos: DemoSet) -> dict[str, np.ndarray]:
        samples = self._samples(demos)
        if len(samples) < self.config.n_components:
            raise ConfigError(
                f"learner 'gmr': {self.config.n_components} components need at least as many samples, "
                f"got {len(samples)}; lower n_components"
            )
        gmm = _gmm_class()(self.config.n_components, random_state=self.config.seed)
        with self._blas_limit():
            gmm.from_samples(samples, n_iter=self.config.n_iter, init_params="kmeans++")
        return {"priors": gmm.priors, "means": gmm.means, "covariances": gmm.covariances}

    def _generate_label(self, state: dict[str, np.ndarray], n_points: int) -> np.ndarray:
        gmm = _gmm_class()(
            len(state["priors"]),
            priors=state["priors"],
            means=state["means"],
            covariances=state["covariances"],
            random_state=self.config.seed,
        )
        with self._blas_limit():
            return gmm.predict(np.array([0]), np.linspace(0.0, 1.0, n_points)[:, None])

    def report(self) -> dict[str, Any]:
        return {**super().report(), "n_components": self.config.n_components}

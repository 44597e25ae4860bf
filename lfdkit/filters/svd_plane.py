"""SVD plane fit and projection of 3D recordings to 2D (paper eq. 7-11).

One plane is fitted to all points of all demonstrations: centre ``mu`` (eq. 8), SVD of the
centred points (eq. 9), normal = right singular vector of the least singular value (eq. 10).
Points are projected onto the plane (eq. 11, about ``mu`` so that planes off the origin work)
and expressed in 2D plane coordinates ``(p - mu) @ basis``; ``inverse`` lifts them back to 3D.

The in-plane axes are chosen to follow the world axes (the two that lie most in the plane), so a
letter written upright on a tilted board stays upright and is never mirrored.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfdkit.errors import DataError
from lfdkit.filters.base import Filter
from lfdkit.registry import FILTERS
from lfdkit.types import DemoSet


def fit_plane(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Fit a plane to ``(n, 3)`` points.

    Returns ``(centre (3,), basis (3, 2), normal (3,), rms residual)``; ``basis`` columns are
    orthonormal in-plane axes with ``cross(basis[:, 0], basis[:, 1]) == normal``.
    """
    centre = points.mean(axis=0)
    _, singular, vt = np.linalg.svd(points - centre, full_matrices=False)
    normal = vt[-1]
    axis_out = int(np.argmax(np.abs(normal)))
    first, second = (i for i in range(3) if i != axis_out)
    u = np.eye(3)[first] - normal * normal[first]
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    if v[second] < 0:
        normal, v = -normal, -v
    residual = float(singular[-1] / np.sqrt(len(points)))
    return centre, np.column_stack([u, v]), normal, residual


@FILTERS.register("svd_plane")
class SvdPlaneFilter(Filter):
    """Project 3D demonstrations onto their common plane, as 2D plane coordinates."""

    def __init__(self, *args: Any, **params: Any) -> None:
        super().__init__(*args, **params)
        self.centre = np.zeros(3)
        self.basis = np.eye(3)[:, :2]
        self.normal = np.array([0.0, 0.0, 1.0])
        self.residual_rms = 0.0
        self.residual_max = 0.0

    def fit(self, demos: DemoSet) -> SvdPlaneFilter:
        if demos.n_dims != 3:
            raise DataError(
                f"filter 'svd_plane' needs 3D demonstrations, got {demos.n_dims}D; "
                "use preprocess=planar for 2D data"
            )
        points = np.concatenate([d.positions for d in demos])
        if len(points) < 3:
            raise DataError("filter 'svd_plane' needs at least 3 points to fit a plane")
        self.centre, self.basis, self.normal, self.residual_rms = fit_plane(points)
        self.residual_max = float(np.abs((points - self.centre) @ self.normal).max())
        return self

    def transform(self, demos: DemoSet) -> DemoSet:
        return demos.replace([d.with_positions(self.forward(d.positions)) for d in demos])

    def forward(self, positions: np.ndarray) -> np.ndarray:
        if positions.shape[-1] != 3:
            raise DataError(f"filter 'svd_plane' maps 3D points, got {positions.shape[-1]}D")
        return (positions - self.centre) @ self.basis

    def inverse(self, positions: np.ndarray) -> np.ndarray:
        if positions.shape[-1] != 2:
            raise DataError(
                f"filter 'svd_plane' lifts 2D plane coordinates back to 3D, got "
                f"{positions.shape[-1]}D; pass the output of this step's forward"
            )
        return self.centre + positions @ self.basis.T

    def figure_data(self) -> dict[str, Any]:
        plane = {"centre": self.centre, "basis": self.basis, "residual_rms": self.residual_rms}
        return {"plane": plane}

    def report(self) -> dict[str, Any]:
        return {
            "normal": self.normal.tolist(),
            "residual_rms": self.residual_rms,
            "residual_max": self.residual_max,
        }

    def state(self) -> dict[str, np.ndarray]:
        return {"centre": self.centre, "basis": self.basis, "normal": self.normal}

    def load_state(self, state: dict[str, np.ndarray]) -> None:
        self.centre, self.basis, self.normal = state["centre"], state["basis"], state["normal"]

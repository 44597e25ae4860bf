"""Discrete DMP baseline (paper eq. 1) from ``movement_primitives``.

One DMP per label. Each training demonstration is imitated separately; the label's DMP takes the
mean forcing-term weights, the mean start, the mean goal and the mean duration, and is integrated
open loop (4th-order Runge-Kutta) to generate.

Demonstrations of 3D positions with orientations (:mod:`lfdkit.channels`) are learnt as poses by
``movement_primitives``' ``CartesianDMP`` (position and unit quaternion, Ude et al. 2014; the
label's start and goal orientations are the mean ones); their other channels (gripper, joints)
and the orientations of other dimensions' data, as log-map columns, by the discrete DMP.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from lfdkit.channels import ChannelLayout
from lfdkit.learners.base import LearnerConfig
from lfdkit.learners.per_label import PerLabelLearner
from lfdkit.primitives import (
    LIBRARY,
    DmpConfig,
    cartesian_dmp_rollout,
    cartesian_dmp_weights,
    dmp_rollout,
    dmp_weights,
)
from lfdkit.registry import LEARNERS
from lfdkit.types import DemoSet


@dataclass(frozen=True)
class DmpLearnerConfig(DmpConfig, LearnerConfig):
    pass


@LEARNERS.register("dmp", DmpLearnerConfig)
class DmpLearner(PerLabelLearner):
    """Dynamic movement primitive ``y'' = alpha_y (beta_y (g - y) - y') + f`` (parameters:
    :class:`DmpLearnerConfig`)."""

    config: DmpLearnerConfig

    library = LIBRARY
    state_keys = ("weights", "start", "goal")
    architecture = ("n_weights_per_dim", "alpha_y", "beta_y")

    @property
    def _poses(self) -> ChannelLayout | None:
        """The channel layout when the demonstrations are 3D poses (CartesianDMP), else None."""
        layout = self.channel_layout
        if layout is not None and layout.reference is not None and layout.n_dims == 3:
            return layout
        return None

    def _fit_label(self, demos: DemoSet) -> dict[str, np.ndarray]:
        layout, c = self._poses, self.config
        columns = [d.positions for d in demos]
        state: dict[str, np.ndarray] = {}
        if layout is not None:  # columns: position (3), orientation (3), then the others
            poses = [np.c_[d.positions[:, :3], layout.exp_map(d.positions[:, 3:6])] for d in demos]
            from scipy.spatial.transform import Rotation

            def mean_pose(index: int) -> np.ndarray:
                position = np.mean([pose[index, :3] for pose in poses], axis=0)
                turn = Rotation.from_quat([pose[index, 3:] for pose in poses]).mean()
                return np.r_[position, turn.as_quat()]

            state["pose_weights"] = np.mean(
                [
                    cartesian_dmp_weights(
                        d.times, pose, c.n_weights_per_dim, c.alpha_y, c.beta_y, c.regularization
                    )
                    for d, pose in zip(demos, poses, strict=True)
                ],
                axis=0,
            )
            state["pose_start"], state["pose_goal"] = mean_pose(0), mean_pose(-1)
            columns = [d.positions[:, 6:] for d in demos]
        width = columns[0].shape[1]
        weights = [
            dmp_weights(d.times, values, c.n_weights_per_dim, c.alpha_y, c.beta_y, c.regularization)
            for d, values in zip(demos, columns, strict=True)
            if width
        ]
        return {
            **state,
            "weights": np.mean(weights, axis=0) if width else np.zeros((0, c.n_weights_per_dim)),
            "start": np.mean([values[0] for values in columns], axis=0),
            "goal": np.mean([values[-1] for values in columns], axis=0),
        }

    def _generate_label(self, state: dict[str, np.ndarray], n_points: int) -> np.ndarray:
        times = np.linspace(0.0, float(state["duration"]), n_points)
        c, layout = self.config, self._poses
        parts = []
        if "pose_weights" in state and layout is not None:
            poses = cartesian_dmp_rollout(
                state["pose_weights"],
                state["pose_start"],
                state["pose_goal"],
                times,
                c.n_weights_per_dim,
                c.alpha_y,
                c.beta_y,
            )
            parts += [poses[:, :3], layout.log_map(poses[:, 3:])]
        if len(state["weights"]):
            parts.append(
                dmp_rollout(
                    state["weights"], state["start"], state["goal"], times, c.alpha_y, c.beta_y
                )
            )
        return np.concatenate(parts, axis=1)

    def report(self) -> dict[str, Any]:
        return {**super().report(), "n_weights_per_dim": self.config.n_weights_per_dim}

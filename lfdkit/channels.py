"""A demonstration's channels beside its positions, as plain feature columns and back.

A :class:`~lfdkit.types.Demonstration` may carry orientations (unit quaternions, xyzw), a gripper
channel (0 open .. 1 closed) and joint angles. Stages that compute on positions (the learners,
the Bézier fit) take the channels as extra columns, in this order:

* orientation: 3 columns, the log map about the set's reference orientation ``r`` (the mean of
  all the set's orientations, scipy's ``Rotation.mean``): the rotation vector of ``r^-1 q``
  (rad). The exp map back, ``q = r exp(v)``, gives unit quaternions by construction. It is
  continuous while the orientations stay within a half turn of the reference;
* gripper: 1 column, clipped back to ``[0, 1]``;
* joints: one column per joint (rad).

:class:`ChannelLayout` holds what the way back needs (the position columns, the reference, the
scale). With ``scale`` the channel columns are multiplied by the RMS spread of the set's
positions, so that a learner normalising every coordinate by one scale (the GAN) weights them
like the positions; linear learners (mean, DMP, ProMP) give the same trajectories at any scale.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from lfdkit.errors import CheckpointError

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation

    from lfdkit.types import Demonstration, DemoSet


def rotations(quats: np.ndarray) -> Rotation:
    """scipy rotations of ``(n, 4)`` (or ``(4,)``) xyzw quaternions."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_quat(quats)


def angle_deg(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Angles in degrees between the rotations of two ``(n, 4)`` quaternion arrays (the sign of
    either does not matter)."""
    relative = rotations(np.atleast_2d(first)).inv() * rotations(np.atleast_2d(second))
    return np.degrees(relative.magnitude())


def slerp(times: np.ndarray, quats: np.ndarray, at: np.ndarray) -> np.ndarray:
    """``(len(at), 4)`` quaternions interpolated along the great circle between the samples
    ``quats`` at ``times`` (increasing), at the times ``at`` (held at the ends)."""
    from scipy.spatial.transform import Slerp

    from lfdkit.types import continuous_quaternions

    at = np.clip(at, times[0], times[-1])
    return continuous_quaternions(Slerp(times, rotations(quats))(at).as_quat())


def at_times(demo: Demonstration, times: np.ndarray) -> dict[str, np.ndarray]:
    """``demo``'s channels at the time stamps ``times`` (s, within its own): orientations by
    slerp, the gripper and joints linearly."""
    times = np.asarray(times, dtype=float)
    out: dict[str, np.ndarray] = {}
    if demo.orientations is not None:
        out["orientations"] = slerp(demo.times, demo.orientations, times)
    if demo.gripper is not None:
        out["gripper"] = np.interp(times, demo.times, demo.gripper)
    if demo.joints is not None:
        out["joints"] = np.stack(
            [np.interp(times, demo.times, column) for column in demo.joints.T], axis=1
        )
    return out


@dataclass(frozen=True)
class ChannelLayout:
    """The feature columns of a demo set's channels, after its ``n_dims`` position columns.

    Attributes:
        n_dims: position columns.
        reference: ``(4,)`` xyzw quaternion the orientations' log map is taken about, or
            ``None`` without orientations.
        gripper: whether a gripper column follows (after the orientation's 3).
        n_joints: joint columns, last.
        joint_names: the joints' names, or ``None``.
        scale: what the channel columns are multiplied by (module docstring).
    """

    n_dims: int
    reference: np.ndarray | None
    gripper: bool
    n_joints: int
    joint_names: tuple[str, ...] | None = None
    scale: float = 1.0

    @classmethod
    def of(cls, demos: DemoSet, scaled: bool = True) -> ChannelLayout | None:
        """The layout of ``demos``' channels (``None``: they carry none); ``scaled``: channel
        columns scaled by the positions' RMS spread."""
        first = demos[0]
        if not first.channels:
            return None
        reference = None
        if first.orientations is not None:
            from scipy.spatial.transform import Rotation

            stacked = np.concatenate([d.orientations for d in demos if d.orientations is not None])
            reference = Rotation.from_quat(stacked).mean().as_quat()
        scale = 1.0
        if scaled:
            positions = np.concatenate([d.positions for d in demos])
            spread = float(np.sqrt(np.mean(np.sum((positions - positions.mean(0)) ** 2, axis=1))))
            scale = spread if spread > 0 else 1.0
        return cls(
            first.n_dims,
            reference,
            first.gripper is not None,
            0 if first.joints is None else first.joints.shape[1],
            first.joint_names,
            scale,
        )

    @property
    def n_features(self) -> int:
        """Channel columns after the positions."""
        return 3 * (self.reference is not None) + int(self.gripper) + self.n_joints

    def features(self, demo: Demonstration) -> np.ndarray:
        """``(n_points, n_features)`` channel columns of ``demo`` (module docstring)."""
        columns = []
        if self.reference is not None and demo.orientations is not None:
            columns.append(self.log_map(demo.orientations))
        if self.gripper and demo.gripper is not None:
            columns.append(self.scale * demo.gripper[:, None])
        if self.n_joints and demo.joints is not None:
            columns.append(self.scale * demo.joints)
        return np.concatenate(columns, axis=1)

    def channels(self, features: np.ndarray) -> dict[str, np.ndarray]:
        """The channels of ``(n_points, n_features)`` columns: orientations by the exp map
        (unit quaternions), the gripper clipped to ``[0, 1]``, the joints."""
        features = np.asarray(features, dtype=float)
        out: dict[str, np.ndarray] = {}
        column = 0
        if self.reference is not None:
            out["orientations"] = self.exp_map(features[:, :3])
            column = 3
        if self.gripper:
            out["gripper"] = np.clip(features[:, column] / self.scale, 0.0, 1.0)
            column += 1
        if self.n_joints:
            out["joints"] = features[:, column : column + self.n_joints] / self.scale
        return out

    def log_map(self, quats: np.ndarray) -> np.ndarray:
        """``(n, 3)`` orientation columns (scaled rotation vectors of ``r^-1 q``) of ``(n, 4)``
        quaternions."""
        assert self.reference is not None, "the layout has no orientations"
        relative = rotations(self.reference).inv() * rotations(quats)
        return self.scale * relative.as_rotvec()

    def exp_map(self, columns: np.ndarray) -> np.ndarray:
        """``(n, 4)`` unit quaternions, sign-continuous, of ``(n, 3)`` orientation columns
        (the inverse of :meth:`log_map`)."""
        from lfdkit.types import continuous_quaternions

        assert self.reference is not None, "the layout has no orientations"
        turned = rotations(self.reference) * _exp(np.asarray(columns, dtype=float) / self.scale)
        return continuous_quaternions(turned.as_quat())

    def stack(self, demo: Demonstration) -> Demonstration:
        """``demo`` with its channels as extra position columns (and no channels)."""
        stacked = np.concatenate([demo.positions, self.features(demo)], axis=1)
        return demo.replace(
            positions=stacked, orientations=None, gripper=None, joints=None, joint_names=None
        )

    def stack_set(self, demos: DemoSet) -> DemoSet:
        """Every demonstration of ``demos`` stacked (:meth:`stack`)."""
        return demos.replace([self.stack(d) for d in demos])

    def split(self, stacked: Demonstration) -> Demonstration:
        """A stacked trajectory (``n_dims + n_features`` columns) as positions and channels."""
        positions = stacked.positions[:, : self.n_dims]
        channels = self.channels(stacked.positions[:, self.n_dims :])
        return stacked.replace(positions=positions, joint_names=self.joint_names, **channels)

    def arrays(self) -> dict[str, np.ndarray]:
        """The layout as arrays (a checkpoint's ``channels.npz``)."""
        arrays = {
            "n_dims": np.array(self.n_dims),
            "gripper": np.array(self.gripper),
            "n_joints": np.array(self.n_joints),
            "scale": np.array(self.scale),
        }
        if self.reference is not None:
            arrays["reference"] = self.reference
        if self.joint_names is not None:
            arrays["joint_names"] = np.array(self.joint_names, dtype=str)
        return arrays

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], source: str) -> ChannelLayout:
        """The layout :meth:`arrays` wrote; CheckpointError naming ``source`` if incomplete."""
        missing = [k for k in ("n_dims", "gripper", "n_joints", "scale") if k not in arrays]
        if missing:
            raise CheckpointError(
                f"{source} lacks {missing}: it is incomplete; retrain the learner"
            )
        names = arrays.get("joint_names")
        return cls(
            int(arrays["n_dims"]),
            arrays.get("reference"),
            bool(arrays["gripper"]),
            int(arrays["n_joints"]),
            None if names is None else tuple(str(n) for n in names),
            float(arrays["scale"]),
        )


def _exp(rotation_vectors: np.ndarray) -> Rotation:
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(rotation_vectors)


def turn(quats: np.ndarray, by: Rotation) -> np.ndarray:
    """``(n, 4)`` orientations turned by the rotation(s) ``by`` (one, or one per sample), in the
    world frame: ``by * q``; sign-continuous."""
    from lfdkit.types import continuous_quaternions

    return continuous_quaternions((by * rotations(quats)).as_quat())

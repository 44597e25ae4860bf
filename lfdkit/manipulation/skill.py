"""A manipulation skill learnt by any lfdkit learner, in task frames (issue 23, item 2).

A recorded episode is cut into **segments** where its gripper command switches (crosses 0.5:
closing or opening). Each segment moves with one **task frame**, an object's pose at the
episode's reset (or the world): Lift's approach and lift follow the cube, Stack's approach
follows cubeA and its carry, release and retreat cubeB, Door's approach and turn-and-pull the
handle. :class:`TaskFrames` names the frame of each segment (``lfdkit experiment=manipulation``
reads it from ``manipulation.frames``).

Each segment of each demonstration (from the step before its switch, the last one's end, so
that consecutive segments share a pose; that step with the segment's own gripper command)
becomes one lfdkit
:class:`~lfdkit.types.Demonstration` of label ``segment<k>`` whose ``positions`` are 7 columns
per control step (:data:`FEATURES`):

* 0-2: the grip site's position m in the segment's position frame (world axes turned by the
  object's yaw, origin at the object);
* 3-5: its orientation as a rotation vector rad, the log map of ``R_ref^-1 R`` where ``R`` is
  the grip site's rotation in the segment's orientation frame and ``R_ref`` the segment's
  reference (the first demonstration's orientation at the segment's start);
* 6: the gripper command, 0 open .. 1 closed.

Any learner fits them (one class per segment). At a new placement, :meth:`Skill.plan` maps
each generated segment back to the world with the objects' poses at reset (the exponential map
gives unit quaternions by construction), makes it end at the demonstrations' mean end in its
frame (``TaskFrames.goal``: where they grasped the cube, whatever the learner's end) and start
where the one before ended: the difference at its start fades out on a minimum-jerk profile
of the segment's progress along its path (``TaskFrames.join``; :func:`join_fade`), so a
segment that moves from one object to another (Stack's carry) leaves where the robot is, and
the last part of an approach (the descent onto the cube) follows the demonstrations' path in
the object's frame. The learnt gripper channel is read as robosuite's 2F-85 takes it, open or
closed (above :data:`GRIPPER_THRESHOLD`): a learner's 0.1 would otherwise hold the fingers
part-way closed.

An object with a rotational symmetry about the vertical (a cube: 90 deg) has several equal
yaws. Fitting picks, per demonstration, the yaw that brings its grip orientation nearest the
first demonstration's; planning picks the one that needs the least turn of the gripper among
those that keep the open fingertips clear of the other objects (Stack's cubeB beside cubeA).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from lfdkit.errors import ConfigError, DataError
from lfdkit.learners.base import Learner
from lfdkit.manipulation import env as envs
from lfdkit.manipulation.episode import Episode
from lfdkit.manipulation.motion import minimum_jerk, minimum_jerk_phase, yaw_of
from lfdkit.types import Demonstration, DemoSet

#: Columns of a segment's features: position m (3), rotation vector rad (3), gripper (1).
FEATURES = 7
#: The gripper command above which the gripper counts as closed (a segment boundary).
GRIPPER_THRESHOLD = 0.5
#: The frame that is the world itself.
WORLD = "world"
#: Distance m from the grip site to each open fingertip of robosuite's 2F-85 along its
#: closing axis (x), and the horizontal distance m a fingertip should keep from another
#: object's centre (a 5 cm cube's half-diagonal, 3.5 cm, and a margin).
FINGERTIP_SPAN = 0.05
#: The smallest scale of each feature column when standardising (:func:`standardisation`):
#: 5 mm, 0.05 rad, and the gripper's own (it is not scaled).
SCALE_FLOOR = np.array([0.005, 0.005, 0.005, 0.05, 0.05, 0.05, 1.0])
CLEARANCE = 0.06
#: How a planned segment may take up the difference at its start (:func:`join_fade`).
JOINS = ("path", "time")
#: A segment whose path moves less than this (m) fades the difference in time (a wait).
JOIN_MIN_PATH = 0.01
#: Where a planned segment may end in its frame (:attr:`TaskFrames.goal`).
GOALS = ("demonstrations", "learnt")


@dataclass(frozen=True)
class SegmentFrame:
    """The frames one segment moves with: its positions in ``position``'s, its orientations in
    ``orientation``'s (an object name of :func:`lfdkit.manipulation.env.object_poses`, or
    ``world``)."""

    position: str
    orientation: str


@dataclass(frozen=True)
class TaskFrames:
    """Which frame each gripper segment of a task moves with, and the objects' symmetries.

    Attributes:
        segments: one :class:`SegmentFrame` per segment, in order.
        symmetry_deg: object name -> the angle deg of its rotational symmetry about the
            vertical (90 for a cube); objects not named have none.
        join: how a planned segment takes up the difference between where the robot is at
            its start and where the learnt segment starts (:func:`join_fade`): ``path``
            (fade it out as the segment's path closes in on its end) or ``time`` (over the
            segment's whole duration).
        goal: where each planned segment ends in its frame: ``demonstrations`` (the mean of
            the demonstrations' ends, position and orientation; the learnt segment's
            difference there fades in along it, on the reverse of the join's profile, as the
            pipeline's generalisers map a trajectory onto its goal) or ``learnt`` (wherever
            the learner's segment ends).
    """

    segments: tuple[SegmentFrame, ...]
    symmetry_deg: Mapping[str, float] = field(default_factory=dict)
    join: str = "path"
    goal: str = "demonstrations"

    @classmethod
    def from_config(cls, node: Mapping[str, Any], task: str) -> TaskFrames:
        """From a config node ``{segments: [frame | {position: a, orientation: b}, ...],
        symmetry_deg: {name: deg}, join: path | time, goal: demonstrations | learnt}`` (a
        frame alone names both); a bad entry is a :class:`ConfigError` naming ``task``."""
        where = f"manipulation.frames.{task.lower()}"
        if not isinstance(node, Mapping) or not isinstance(node.get("segments"), list):
            raise ConfigError(f"{where} = {node!r} should be a mapping with a 'segments' list")
        names = {WORLD, *envs.OBJECT_OBSERVATIONS[envs.check_task(task)]}
        segments = []
        for entry in node["segments"]:
            if isinstance(entry, str):
                entry = {"position": entry, "orientation": entry}
            if not isinstance(entry, Mapping) or set(entry) != {"position", "orientation"}:
                raise ConfigError(
                    f"{where}: segment {entry!r} should be a frame name or "
                    "{position: NAME, orientation: NAME}"
                )
            for value in entry.values():
                if value not in names:
                    raise ConfigError(
                        f"{where}: unknown frame {value!r}; {task} has {sorted(names)}"
                    )
            segments.append(SegmentFrame(str(entry["position"]), str(entry["orientation"])))
        symmetry = dict(node.get("symmetry_deg") or {})
        for name, degrees in symmetry.items():
            if name not in names or not isinstance(degrees, (int, float)) or degrees <= 0:
                raise ConfigError(
                    f"{where}.symmetry_deg: {name}: {degrees!r} should be an object of {task} "
                    "and an angle above 0 deg"
                )
        if not segments:
            raise ConfigError(f"{where}.segments is empty; name one frame per gripper segment")
        join, goal = node.get("join", "path"), node.get("goal", "demonstrations")
        if join not in JOINS:
            raise ConfigError(f"{where}.join = {join!r} should be one of {list(JOINS)}")
        if goal not in GOALS:
            raise ConfigError(f"{where}.goal = {goal!r} should be one of {list(GOALS)}")
        unknown = set(node) - {"segments", "symmetry_deg", "join", "goal"}
        if unknown:
            raise ConfigError(
                f"{where}: unknown key(s) {sorted(unknown)}; it takes segments, symmetry_deg, "
                "join and goal"
            )
        return cls(tuple(segments), symmetry, str(join), str(goal))

    def period(self, name: str) -> float:
        """The symmetry of frame ``name``, rad (2 pi: none)."""
        return float(np.radians(self.symmetry_deg.get(name, 360.0)))


#: Each task's frames: Lift and Door wait and check the gripper in the world, then approach and
#: act with the object; Stack approaches cubeA and carries it onto cubeB, keeping cubeA's grip
#: orientation.
DEFAULT_FRAMES: dict[str, TaskFrames] = {
    "Lift": TaskFrames.from_config(
        {"segments": ["world", "world", "cube", "cube"], "symmetry_deg": {"cube": 90}}, "Lift"
    ),
    "Stack": TaskFrames.from_config(
        {
            "segments": [
                "world",
                "world",
                "cubeA",
                {"position": "cubeB", "orientation": "cubeA"},
                {"position": "cubeB", "orientation": "cubeA"},
            ],
            "symmetry_deg": {"cubeA": 90, "cubeB": 90},
        },
        "Stack",
    ),
    "Door": TaskFrames.from_config({"segments": ["world", "world", "handle", "handle"]}, "Door"),
}


def segment_bounds(gripper: np.ndarray, threshold: float = GRIPPER_THRESHOLD) -> list[slice]:
    """The segments of a gripper command ``(T,)`` (0 open .. 1 closed): a new one starts at
    each step where it crosses ``threshold``. Returns the slices, in order, covering all steps."""
    closed = np.asarray(gripper, dtype=float) > threshold
    switches = np.flatnonzero(closed[1:] != closed[:-1]) + 1
    edges = [0, *switches.tolist(), len(closed)]
    return [slice(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)]


def yaw_turn(yaw: float) -> Rotation:
    """The rotation by ``yaw`` rad about the world's vertical."""
    return Rotation.from_rotvec([0.0, 0.0, yaw])


def base_frames(object_poses: Mapping[str, np.ndarray]) -> dict[str, tuple[np.ndarray, float]]:
    """Each object's frame ``(origin (3,) m, yaw rad)`` from its pose ``(7,)`` (position,
    xyzw), and ``world`` ``(0, 0)``. The yaw is the heading of the object's x axis (for the
    door's handle, the latch body's, whose orientation :func:`envs.object_poses` gives it)."""
    frames = {WORLD: (np.zeros(3), 0.0)}
    for name, pose in object_poses.items():
        frames[name] = (np.asarray(pose[:3], dtype=float), yaw_of(np.asarray(pose[3:7])))
    return frames


def to_frame(
    positions: np.ndarray, rotations: Rotation, origin: np.ndarray, yaw: float, orient_yaw: float
) -> tuple[np.ndarray, Rotation]:
    """World positions ``(n, 3)`` m and rotations into a frame at ``origin`` turned by
    ``yaw`` (positions) and ``orient_yaw`` (orientations)."""
    local = yaw_turn(-yaw).apply(np.asarray(positions) - origin)
    return local, yaw_turn(-orient_yaw) * rotations


def from_frame(
    positions: np.ndarray, rotations: Rotation, origin: np.ndarray, yaw: float, orient_yaw: float
) -> tuple[np.ndarray, Rotation]:
    """The inverse of :func:`to_frame`: frame positions and rotations back to the world."""
    return yaw_turn(yaw).apply(positions) + origin, yaw_turn(orient_yaw) * rotations


def features(
    local: np.ndarray, rotations: Rotation, reference: Rotation, gripper: np.ndarray
) -> np.ndarray:
    """``(n, 7)`` features (:data:`FEATURES`) of frame positions, rotations and the gripper."""
    rotvecs = (reference.inv() * rotations).as_rotvec()
    return np.column_stack([local, rotvecs, gripper])


def _angle(a: Rotation, b: Rotation) -> float:
    return float(np.linalg.norm((a * b.inv()).as_rotvec()))


@dataclass
class Skill:
    """A task's skill: the frames, each segment's reference orientation, and the fitted
    learner (one class ``segment<k>`` per segment).

    Attributes:
        task: "Lift", "Stack" or "Door".
        frames: the segments' frames.
        references: ``(n_segments, 4)`` xyzw, each segment's reference orientation in its
            orientation frame.
        learner: fitted on the segments' features, standardised (:func:`standardisation`).
        centres, scales: ``(n_segments, 7)``, each segment's standardisation.
        info: what fitting did (demonstrations used and left out, fit time s).
        goals: ``(n_segments, 6)``, each segment's mean end over the demonstrations in its
            frame (position m, rotation vector about its reference); ``None``: none (then
            the segments end where the learner's do, whatever ``frames.goal`` says).
    """

    task: str
    frames: TaskFrames
    references: np.ndarray
    learner: Learner
    centres: np.ndarray
    scales: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)
    goals: np.ndarray | None = None

    def plan(
        self,
        object_poses: Mapping[str, np.ndarray],
        start_pos: np.ndarray,
        start_quat: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The world trajectory ``(times (T,) s, positions (T, 3) m, quats (T, 4) xyzw,
        gripper (T,))`` at a placement whose objects are at ``object_poses`` (name -> ``(7,)``
        at reset), from the grip site's pose ``start_pos``, ``start_quat`` there."""
        frames = base_frames(object_poses)
        chosen: dict[str, float] = {WORLD: 0.0}
        position = np.asarray(start_pos, dtype=float)
        rotation = Rotation.from_quat(start_quat)
        times, positions, quats, grippers = [], [], [], []
        offset = 0.0
        for index, frame in enumerate(self.frames.segments):
            generated = self.learner.generate(segment_label(index))
            values = generated.positions * self.scales[index] + self.centres[index]
            rotations = Rotation.from_quat(self.references[index]) * Rotation.from_rotvec(
                values[:, 3:6]
            )
            if self.goals is not None and self.frames.goal == "demonstrations":
                values, rotations = _onto_goal(
                    values, rotations, self.goals[index], self.references[index], self.frames.join
                )
            if frame.orientation not in chosen:
                chosen[frame.orientation] = self._choose_yaw(
                    frame, frames, chosen, values[-1:, :3], rotations[-1:], rotation
                )
            position_yaw = chosen.get(frame.position, frames[frame.position][1])
            world_pos, world_rot = from_frame(
                values[:, :3],
                rotations,
                frames[frame.position][0],
                position_yaw,
                chosen[frame.orientation],
            )
            world_pos, world_rot = _joined(
                world_pos, world_rot, position, rotation, self.frames.join
            )
            kept = slice(0 if index == 0 else 1, None)  # a later one's first step: the last one's
            times.append(offset + (generated.times - generated.times[0])[kept])
            offset = times[-1][-1]
            positions.append(world_pos[kept])
            quats.append(world_rot[kept].as_quat())
            grippers.append((values[kept, 6] > GRIPPER_THRESHOLD).astype(float))
            position, rotation = world_pos[-1], world_rot[-1]
        return (
            np.concatenate(times),
            np.concatenate(positions),
            envs.continuous_quats(np.concatenate(quats)),
            np.concatenate(grippers),
        )

    def _choose_yaw(
        self,
        frame: SegmentFrame,
        frames: Mapping[str, tuple[np.ndarray, float]],
        chosen: Mapping[str, float],
        end_position: np.ndarray,
        end: Rotation,
        current: Rotation,
    ) -> float:
        """Of the yaws of ``frame.orientation`` equal under its symmetry, the one that turns
        the gripper least from ``current`` (world) to the segment's last pose (``end_position``
        ``(1, 3)`` and ``end`` (one rotation) in the frame), among those whose open fingertips stay :data:`CLEARANCE`
        from every other object (else the one that keeps them farthest)."""
        name = frame.orientation
        origin, yaw = frames[frame.position][0], frames[name][1]
        period = self.frames.period(name)
        others = [p for n, (p, _) in frames.items() if n not in (WORLD, frame.position, name)]
        scored = []
        for option in (yaw + k * period for k in range(max(1, round(2 * np.pi / period)))):
            position_yaw = option if frame.position == name else chosen.get(frame.position, yaw)
            position, rotation = from_frame(end_position, end, origin, position_yaw, option)
            closing = rotation[0].apply([1.0, 0.0, 0.0])
            tips = position[0] + np.outer([-FINGERTIP_SPAN, FINGERTIP_SPAN], closing)
            clearance = min(
                (float(np.linalg.norm((tips - other)[:, :2], axis=1).min()) for other in others),
                default=np.inf,
            )
            scored.append((option, _angle(rotation[0], current), clearance))
        clear = [entry for entry in scored if entry[2] >= CLEARANCE]
        if clear:
            return min(clear, key=lambda entry: entry[1])[0]
        return max(scored, key=lambda entry: entry[2])[0]


def segment_label(index: int) -> str:
    """The learner's class of segment ``index``."""
    return f"segment{index}"


def join_fade(positions: np.ndarray, join: str = "path") -> np.ndarray:
    """``(T,)`` the share, 1 at the first step to 0 at the last, of the difference at a
    segment's start that is left at each step of its path ``positions`` ``(T, 3)`` m
    (:attr:`TaskFrames.join`). ``path``: a minimum-jerk profile of the path's progress towards
    its end (1 - its distance to the end over the largest such distance, never going back), so
    the difference is gone by the time the segment closes in on its end, and the last part
    (the descent onto a grasp, the lowering onto a cube) follows the learnt path in its frame;
    a segment that moves less than :data:`JOIN_MIN_PATH`, or ends within it of where it
    started, fades in time instead. ``time``: a minimum-jerk profile of the segment's
    duration."""
    n_steps = len(positions)
    if n_steps == 1:
        return np.ones(1)
    fade = 1.0 - np.concatenate([[0.0], minimum_jerk(n_steps - 1)])
    remaining = np.linalg.norm(positions - positions[-1], axis=1)
    if join == "time" or remaining.max() < JOIN_MIN_PATH or remaining[0] < JOIN_MIN_PATH:
        return fade
    progress = np.maximum.accumulate(1.0 - remaining / remaining.max())
    progress = np.clip((progress - progress[0]) / (1.0 - progress[0]), 0.0, 1.0)
    return 1.0 - minimum_jerk_phase(progress)


def _joined(
    positions: np.ndarray,
    rotations: Rotation,
    position: np.ndarray,
    rotation: Rotation,
    join: str = "path",
) -> tuple[np.ndarray, Rotation]:
    """A segment moved to start at ``position`` and ``rotation``: its difference there fades
    out to none at its end, on :func:`join_fade`'s profile."""
    fade = join_fade(positions, join)
    moved = positions + fade[:, None] * (position - positions[0])
    turn = (rotation * rotations[0].inv()).as_rotvec()
    return moved, Rotation.from_rotvec(fade[:, None] * turn) * rotations


def _onto_goal(
    values: np.ndarray, rotations: Rotation, goal: np.ndarray, reference: np.ndarray, join: str
) -> tuple[np.ndarray, Rotation]:
    """A segment's features ``values`` ``(T, 7)`` and orientations in its frame moved to end
    at ``goal`` ``(6,)`` (position, rotation vector about ``reference``): the difference at
    the end fades in from none at the start, on the reverse of :func:`join_fade`'s profile."""
    ramp = 1.0 - join_fade(values[:, :3], join)
    moved = values.copy()
    moved[:, :3] += ramp[:, None] * (goal[:3] - values[-1, :3])
    target = Rotation.from_quat(reference) * Rotation.from_rotvec(goal[3:6])
    turn = (target * rotations[-1].inv()).as_rotvec()
    return moved, Rotation.from_rotvec(ramp[:, None] * turn) * rotations


def segment_demos(
    episodes: Sequence[Episode], frames: TaskFrames
) -> tuple[list[list[Demonstration]], np.ndarray, dict[str, Any]]:
    """Each usable episode's segments as feature demonstrations (see the module's docstring).

    Returns ``(per_segment, references, info)``: ``per_segment[k]`` the demonstrations of
    segment ``k``, ``references`` ``(n_segments, 4)`` xyzw, and which episodes were used and
    which left out (a failed one, or one with another number of gripper segments than
    ``frames`` names, as a retried grasp has). Raises :class:`DataError` when none is usable.
    """
    n_segments = len(frames.segments)
    usable, left_out = [], {}
    for episode in episodes:
        bounds = segment_bounds(episode.gripper)
        if not episode.success:
            left_out[episode.seed] = "failed"
        elif len(bounds) != n_segments:
            left_out[episode.seed] = f"{len(bounds)} gripper segments, not {n_segments}"
        else:
            usable.append((episode, bounds))
    if not usable:
        raise DataError(
            f"skill: none of the {len(episodes)} episodes has the {n_segments} gripper "
            f"segments the frames name ({left_out}); record more demonstrations"
        )
    per_segment: list[list[Demonstration]] = [[] for _ in range(n_segments)]
    references: list[Rotation] = []
    first_ends: dict[str, Rotation] = {}
    for number, (episode, bounds) in enumerate(usable):
        frames_at_reset = base_frames({k: v[0] for k, v in episode.object_poses.items()})
        chosen = {WORLD: 0.0}
        rotations_all = Rotation.from_quat(episode.eef_quat)
        for index, (frame, cut) in enumerate(zip(frames.segments, bounds, strict=True)):
            # a segment after the first starts at the step before it: the two share a pose
            bound = slice(max(0, cut.start - 1), cut.stop)
            name = frame.orientation
            if name not in chosen:
                end = rotations_all[bound.stop - 1]
                yaw = frames_at_reset[name][1]
                if name not in first_ends:
                    first_ends[name] = yaw_turn(-yaw) * end
                    chosen[name] = yaw
                else:
                    period = frames.period(name)
                    options = [yaw + k * period for k in range(max(1, round(2 * np.pi / period)))]
                    chosen[name] = min(
                        options,
                        key=lambda option: _angle(yaw_turn(-option) * end, first_ends[name]),
                    )
            origin, yaw = frames_at_reset[frame.position]
            local, rotations = to_frame(
                episode.eef_pos[bound],
                rotations_all[bound],
                origin,
                chosen.get(frame.position, yaw),
                chosen[name],
            )
            if number == 0:
                references.append(rotations[0])
            # the shared first step takes this segment's gripper command (its pose only joins
            # the two; a learner smoothing a step there would delay the grasp or the release)
            gripper = episode.gripper[bound].copy()
            gripper[0] = episode.gripper[cut.start]
            values = features(local, rotations, references[index], gripper)
            times = episode.times[bound] - episode.times[bound][0]
            if len(times) < 2:
                raise DataError(
                    f"skill: segment {index} of the {episode.task} episode at seed "
                    f"{episode.seed} is one step long; a gripper command flickered"
                )
            per_segment[index].append(
                Demonstration(
                    values, times, segment_label(index), "skill", f"{episode.task}#{episode.seed}"
                )
            )
    info = {"used": [e.seed for e, _ in usable], "left_out": left_out}
    return per_segment, np.array([r.as_quat() for r in references]), info


def fit_skill(
    task: str, episodes: Sequence[Episode], learner: Learner, frames: TaskFrames | None = None
) -> Skill:
    """A :class:`Skill` of ``task`` with ``learner`` fitted on the episodes' segments."""
    frames = frames or DEFAULT_FRAMES[envs.check_task(task)]
    per_segment, references, info = segment_demos(episodes, frames)
    centres, scales = standardisation(per_segment)
    demos = DemoSet(
        tuple(
            d.with_positions((d.positions - centres[k]) / scales[k])
            for k, segment in enumerate(per_segment)
            for d in segment
        ),
        name=f"{task} skill",
    )
    started = time.perf_counter()
    learner.fit(demos)
    info["fit_s"] = time.perf_counter() - started
    goals = np.array([np.mean([d.positions[-1, :6] for d in s], axis=0) for s in per_segment])
    return Skill(task, frames, references, learner, centres, scales, info, goals)


def standardisation(
    per_segment: Sequence[Sequence[Demonstration]],
) -> tuple[np.ndarray, np.ndarray]:
    """Each segment's per-column centre and scale ``(n_segments, 7)``: the mean and standard
    deviation of its demonstrations' positions and rotation vectors, the deviation no smaller
    than :data:`SCALE_FLOOR` (a column that hardly varies, such as the arm waiting, is not
    blown up); the gripper column is kept as it is (centre 0, scale 1). The learners see every
    segment standardised, so that one network learning all of them (the GAN, with one scale
    for all its classes) resolves a grasp that moves millimetres as finely as an approach that
    moves decimetres; the linear learners (mean, DMP, ProMP) learn the same trajectories
    either way."""
    centres, scales = [], []
    for segment in per_segment:
        values = np.concatenate([d.positions for d in segment])
        centre = values.mean(axis=0)
        scale = np.maximum(values.std(axis=0), SCALE_FLOOR)
        centre[6], scale[6] = 0.0, 1.0
        centres.append(centre)
        scales.append(scale)
    return np.array(centres), np.array(scales)


__all__ = [
    "DEFAULT_FRAMES",
    "FEATURES",
    "SegmentFrame",
    "Skill",
    "TaskFrames",
    "base_frames",
    "fit_skill",
    "from_frame",
    "segment_bounds",
    "segment_demos",
    "to_frame",
]

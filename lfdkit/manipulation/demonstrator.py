"""Scripted demonstrators for robosuite's Lift, Stack and Door with the UR5e.

Each demonstrator is a list of phases of grip-site pose waypoints and gripper commands, run by
a :class:`~lfdkit.manipulation.motion.Driver` that checks the reached pose after each move.
Human-like variation comes from a seeded generator (:class:`Style`): the speed of the whole
demonstration, a smooth sideways bow of the long moves, a grasp offset of a few millimetres, a
yaw jitter that still grasps, and short pauses between phases.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from lfdkit.manipulation import env as envs
from lfdkit.manipulation.episode import Episode, Recorder
from lfdkit.manipulation.motion import (
    Driver,
    Tolerance,
    closing_yaw,
    minimum_jerk,
    minimum_jerk_phase,
    nearest_equivalent,
    top_down_quat,
    yaw_of,
)


@dataclass(frozen=True)
class Style:
    """One demonstration's human-like variation.

    Attributes:
        speed: duration scale of every move (above 1 slower).
        bow: sideways bow m of the approach and transfer moves at their middle (signed).
        grasp_offset: ``(2,)`` m horizontal offset of the grasp point from the object's.
        yaw_jitter: rad added to the grasp yaw (a diagonal grasp of a 4 cm cube holds through a
            fast carry within 3 deg of the diagonal, 9 of 10 at 5 deg, 1 in 4 at 8 deg).
        pause_s: pause after each phase, s.
    """

    speed: float = 1.0
    bow: float = 0.0
    grasp_offset: tuple[float, float] = (0.0, 0.0)
    yaw_jitter: float = 0.0
    pause_s: float = 0.0

    @classmethod
    def draw(cls, rng: np.random.Generator, variation: float = 1.0) -> Style:
        """A style drawn from ``rng``; ``variation`` scales every spread (0: nominal)."""
        return cls(
            speed=float(np.exp(variation * rng.normal(0.0, 0.15))),
            bow=float(variation * rng.uniform(-0.03, 0.03)),
            grasp_offset=tuple(variation * rng.uniform(-0.003, 0.003, size=2)),
            yaw_jitter=float(variation * np.radians(rng.uniform(-3.0, 3.0))),
            pause_s=float(variation * rng.uniform(0.0, 0.25)),
        )


def demonstrate(
    task: str,
    seed: int,
    style: Style | None = None,
    rng_seed: int | None = None,
    variation: float = 1.0,
    env=None,  # noqa: ANN001 - a robosuite environment to reuse
    frame_every: int = 0,
) -> Episode:
    """One scripted demonstration of ``task`` at env ``seed``.

    The style is ``style``, or drawn from ``default_rng(rng_seed)`` (``rng_seed`` defaults to
    ``seed``) with ``variation``. ``env`` (from :func:`~lfdkit.manipulation.env.make_env` for
    the same task) is reused if given, else one is built.
    """
    envs.check_task(task)
    if style is None:
        rng = np.random.default_rng(seed if rng_seed is None else rng_seed)
        style = Style.draw(rng, variation)
    if env is None:
        env = envs.make_env(task, seed, render=frame_every > 0)
        observation = env._get_observations(force_update=True)
    else:
        observation = envs.reset_to_seed(env, seed)
    recorder = Recorder(env, task, seed, observation, frame_every)
    driver = Driver(recorder, speed=style.speed)
    # robosuite drops the objects from 1 cm above their rest; read them once they have landed.
    driver.phase = "start"
    driver.wait(SETTLE_S + style.pause_s)
    # Closing and opening robosuite's 2F-85 once before the first grasp makes the grasps that
    # follow much firmer (measured: 10 of 10 cubes held through fast carries, against about
    # half without).
    driver.phase = "gripper-check"
    driver.grip(1.0, 0.8)
    driver.grip(0.0, 0.6)
    outcome = RECIPES[task](driver, style)
    return recorder.episode({"style": asdict(style), "log": driver.log, **outcome})


def _pause(driver: Driver, style: Style) -> None:
    if style.pause_s > 0:
        driver.wait(style.pause_s)


#: Time for the objects to land at the start, s.
SETTLE_S = 0.3
#: Height of the grip site above the table top when grasping a cube, m: the open fingertips
#: just touch the table. robosuite's 2F-85 grips a 4 cm cube firmly only from there (measured
#: over 16 Stack placements: all held 3 s; 4 mm higher, or pressing into the table, about
#: half did).
GRASP_HEIGHT = 0.008
#: Gap m between the pads of robosuite's 2F-85 closed on nothing (its linkage stops there).
GRIPPER_STALL_GAP = 0.054
#: Time to close on a cube, s.
CLOSE_S = 0.6
#: A cube held by robosuite's closed 2F-85 is dropped when the finger linkage gives way,
#: about 3.4 s after the close command or later, so the carry after a grasp is kept short:
#: its moves are never slowed by more than this factor.
CARRY_SPEED_LIMIT = 1.1


def _grasp_yaw(cube: np.ndarray, driver: Driver, style: Style, avoid: np.ndarray | None) -> float:
    """The closing axis across one of the cube's diagonals (robosuite's 2F-85 stops about
    5.5 cm apart, wider than a 4 cm cube's faces): the diagonal more across the direction to
    ``avoid`` (another object's position, so the open fingers miss it), else the one nearest
    the gripper's current yaw; of its two directions, the one nearest the current yaw."""
    current = closing_yaw(driver.goal_quat)
    options = [yaw_of(cube[3:]) + np.pi / 4, yaw_of(cube[3:]) + 3 * np.pi / 4]
    options = [nearest_equivalent(yaw, current, np.pi) for yaw in options]
    if avoid is not None:
        towards = np.arctan2(*(avoid[:2] - cube[:2])[::-1])
        yaw = max(options, key=lambda option: abs(np.sin(option - towards)))
    else:
        yaw = min(options, key=lambda option: abs(option - current))
    return yaw + style.yaw_jitter


def _grasp_cube(driver: Driver, style: Style, name: str, avoid: str | None, first: bool) -> None:
    """Grasp cube ``name`` from above across a diagonal, the open fingers just touching the
    table; ``first`` is the first attempt (the approach is bowed)."""
    env = driver.env
    poses = envs.object_poses(env)
    cube = poses[name]
    quat = top_down_quat(_grasp_yaw(cube, driver, style, poses.get(avoid or "")))
    grasp = np.array([*(cube[:2] + style.grasp_offset), float(env.table_offset[2]) + GRASP_HEIGHT])
    driver.phase = "approach"
    driver.gripper = 0.0
    bow = style.bow if first else 0.0
    driver.move(grasp + [0, 0, 0.05], quat, 1.4, bow=bow, tolerance=Tolerance(0.002, 0.03, 60))
    _pause(driver, style)
    driver.phase = "pre-grasp"
    driver.move(
        grasp + [0, 0, 0.015], quat, 0.5, tolerance=Tolerance(0.0015, 0.03, 40), keep_offset=True
    )
    driver.phase = "grasp"
    driver.move(grasp, quat, 0.4, tolerance=Tolerance(0.0015, 0.03, 20), keep_offset=True)
    driver.grip(1.0, CLOSE_S)


def _holds(driver: Driver, name: str) -> bool:
    """Whether cube ``name`` is off the table (3 cm or more) and within 3 cm of the grip site."""
    env = driver.env
    cube = envs.object_poses(env)[name][:3]
    site, _ = driver.recorder.eef_pose()
    table = float(env.table_offset[2])
    return bool(cube[2] > table + 0.05 and np.linalg.norm(cube - site) < 0.03 + 0.02)


def _let_go(driver: Driver) -> None:
    """Open the gripper and back off 5 cm upwards (before another attempt)."""
    driver.phase = "regrasp"
    driver.grip(0.0, 0.4)
    driver.move(driver.goal_pos + [0, 0, 0.05], None, 0.5)


def _site_for(driver: Driver, name: str, target: np.ndarray) -> np.ndarray:
    """Where the grip site must go for the held object ``name`` to be at ``target`` (3,)."""
    site, _ = driver.recorder.eef_pose()
    return target + site - envs.object_poses(driver.env)[name][:3]


def lift(driver: Driver, style: Style, attempts: int = 3) -> dict:
    """Lift: grasp the cube from above across a diagonal and raise it 12 cm."""
    speed = driver.speed
    for attempt in range(attempts):
        driver.speed = speed
        _grasp_cube(driver, style, "cube", None, attempt == 0)
        driver.speed = min(speed, CARRY_SPEED_LIMIT)
        driver.phase = "lift"
        driver.move(driver.goal_pos + [0, 0, 0.12], None, 1.2, tolerance=Tolerance(0.01, 0.1, 6))
        if _holds(driver, "cube"):
            break
        _let_go(driver)
    driver.wait(0.3)
    return {"attempts": attempt + 1}


def carry_path(
    start: np.ndarray,
    end: np.ndarray,
    top: float,
    n_steps: int,
    blocked: Callable[[np.ndarray], bool],
) -> np.ndarray:
    """``(n_steps, 3)`` positions m from ``start`` up to height ``top``, over, and down to
    ``end``: the rise takes the first 40 % of the time and the descent the last 30 %, each a
    minimum-jerk profile; the horizontal minimum-jerk move ends at 85 % and starts as early as
    it can without a position for which ``blocked`` is true (before the descent)."""
    times = np.arange(1, n_steps + 1) / n_steps
    rise = _profile(times, 0.0, 0.4)
    descent = _profile(times, 0.7, 1.0)
    heights = start[2] + rise * (top - start[2]) - descent * (top - end[2])
    path = np.empty((n_steps, 3))
    for begin in np.arange(0.0, 0.45, 0.05):
        horizontal = _profile(times, begin, 0.85)
        path[:, :2] = start[:2] + horizontal[:, None] * (end[:2] - start[:2])
        path[:, 2] = heights
        if not any(blocked(point) for point in path[times < 0.7]):
            break
    return path


def _profile(times: np.ndarray, begin: float, end: float) -> np.ndarray:
    """Minimum-jerk phase in [0, 1] of ``times`` (fractions) for a move from ``begin`` to
    ``end``."""
    return minimum_jerk_phase(np.clip((times - begin) / (end - begin), 0.0, 1.0))


#: Half-sizes of Stack's cubes, m (robosuite's defaults: cubeA 2 cm, cubeB 2.5 cm).
CUBE_A_HALF = 0.02
CUBE_B_HALF = 0.025


def stack(driver: Driver, style: Style, attempts: int = 3) -> dict:
    """Stack: grasp cubeA, carry it up, over and down onto cubeB in one quick move, release.

    robosuite's 2F-85 releases a cube calmly only within about 2.2 s of closing on it (after
    that the linkage snaps open and flings it), so the carry is one path: up until cubeA's
    bottom is 1.5 cm above cubeB's top, over, and down to 2 mm above it, followed by a short
    correction of cubeA's own measured position.
    """
    env = driver.env
    speed = driver.speed
    outcome: dict = {}
    for attempt in range(attempts):
        driver.speed = speed
        _grasp_cube(driver, style, "cubeA", "cubeB", attempt == 0)
        closed_at = driver.recorder.n_steps - int(round(CLOSE_S * envs.CONTROL_FREQ))
        if _carry_onto_b(driver, style):
            break
        _let_go(driver)
    outcome["attempts"] = attempt + 1
    poses = envs.object_poses(env)
    outcome["placement_error_mm"] = round(
        1000 * float(np.linalg.norm(poses["cubeA"][:2] - poses["cubeB"][:2])), 1
    )
    outcome["carry_s"] = round((driver.recorder.n_steps - closed_at) / envs.CONTROL_FREQ, 2)
    driver.phase = "release"
    driver.grip(0.0, 0.5)
    driver.phase = "retreat"
    driver.move(driver.goal_pos + [0, 0, 0.08], None, 0.8)
    driver.wait(0.3)
    poses = envs.object_poses(env)
    outcome.update(
        final_height_mm=round(1000 * (poses["cubeA"][2] - poses["cubeB"][2]), 1),
        touching=bool(env.check_contact(env.cubeA, env.cubeB)),
        still_grasped=bool(env._check_grasp(env.robots[0].gripper["right"], env.cubeA)),
    )
    return outcome


def _carry_onto_b(driver: Driver, style: Style) -> bool:
    """Carry the grasped cubeA onto cubeB (see :func:`stack`); whether it got there in hand."""
    env = driver.env
    poses = envs.object_poses(env)
    cube_a, cube_b = poses["cubeA"][:3], poses["cubeB"][:3]
    site, _ = driver.recorder.eef_pose()
    held = site - cube_a
    b_top = cube_b[2] + CUBE_B_HALF
    resting = np.array([cube_b[0], cube_b[1], b_top + CUBE_A_HALF + 0.002])
    # The cube settles about 1 cm lower in the fingers as it leaves the table.
    sag = 0.01
    footprint = (CUBE_A_HALF + CUBE_B_HALF) * np.sqrt(2)

    def blocked(site_position: np.ndarray) -> bool:
        centre = site_position - held - [0, 0, sag]
        near = np.linalg.norm(centre[:2] - cube_b[:2]) < footprint
        return bool(near and centre[2] - CUBE_A_HALF < b_top + 0.005)

    distance = float(np.linalg.norm(cube_b[:2] - cube_a[:2]))
    duration = (0.8 + 2.0 * distance) * min(driver.speed, CARRY_SPEED_LIMIT)
    n_steps = max(10, int(round(duration * envs.CONTROL_FREQ)))
    top = b_top + 0.015 + CUBE_A_HALF + sag
    path = carry_path(site, resting + held, top + held[2], n_steps, blocked)
    bow = style.bow * np.sin(np.pi * np.linspace(0.0, 1.0, n_steps))
    path[:, :2] += bow[:, None] * _side(cube_b - cube_a)[:2]
    driver.phase = "move"
    driver.follow(path)
    if not _holds(driver, "cubeA"):
        return False
    driver.phase = "place"
    for _ in range(PLACE_STEPS):
        error = resting - envs.object_poses(env)["cubeA"][:3]
        if np.linalg.norm(error) < 0.002:
            break
        driver.goal_pos = driver.goal_pos + 0.5 * error
        driver.wait(1 / envs.CONTROL_FREQ)
    return True


#: Most control steps spent correcting cubeA's own position over cubeB before releasing.
PLACE_STEPS = 6


def _side(direction: np.ndarray) -> np.ndarray:
    """Unit horizontal vector perpendicular to ``direction``'s horizontal part."""
    side = np.array([-direction[1], direction[0], 0.0])
    return side / max(float(np.linalg.norm(side)), 1e-9)


#: Door: the lever's centre line is 10 cm in front of the latch joint; the lever is 4 cm tall.
LEVER_OFFSET = 0.10
LEVER_HALF_HEIGHT = 0.02
#: Where along the lever (from the latch axis) the gripper takes it, m (the lever is 15 cm).
LEVER_GRASP_RADIUS = 0.11
#: Shift m of the grasp along the lever on the first, second and third try.
LEVER_RETRY_SHIFTS = (0.0, -0.02, 0.02)
#: How far the lever turn is commanded, rad: past the latch joint's stop at 1.57 rad, so the
#: upper finger pins the lever against the stop (robosuite's latch clears the frame from
#: about 1.2 rad) and that contact's friction drags the door open.
LEVER_TURN = 2.0
#: The approach turned about the vertical from the door's normal towards the robot, rad:
#: straight along the normal the UR5e's forearm hits the gripper.
DOOR_APPROACH_YAW = np.radians(-30.0)
#: How far the door is pulled open, rad (success is above 0.3; its stop is at 0.4).
DOOR_PULL = 0.38


def door(driver: Driver, style: Style, attempts: int = 3) -> dict:
    """Door: take the lever from the front, turn it down about the latch axis while rolling
    the wrist with it, then pull the door open along the arc about the hinge and hold it;
    if the door is not open past robosuite's 0.3 rad after that (the finger slid off the
    lever), back off and try again.

    robosuite's 2F-85 cannot squeeze anything thinner than about 5.4 cm, and the lever is 4 cm
    tall: the closed fingers cage it, the upper finger just above its top. Turning pushes the
    lever down with that finger, onto the latch's stop; pressed there, the finger drags the
    lever and the door along the hinge arc by friction.
    """
    env = driver.env
    for attempt in range(attempts):
        turned = _turn_and_pull(driver, style, attempt)
        if env._check_success():
            break
        driver.phase = "regrasp"
        driver.relax(0.2)
        driver.grip(0.0, 0.4)
        backwards = Rotation.from_quat(driver.goal_quat).apply([0.0, 0.0, -0.1])
        driver.move(driver.goal_pos + backwards, None, 0.8)
    # Stop pressing and hold the door open. (Letting go was tried: once the lever springs
    # back, robosuite's nearly free door, hinge damping 0.1 and no friction, swings back
    # below 0.3 rad in most tries.)
    driver.phase = "hold"
    driver.relax(0.5)
    return {
        "attempts": attempt + 1,
        "lever_turned_rad": round(turned, 3),
        "hinge_rad": round(float(env.sim.data.qpos[env.hinge_qpos_addr]), 3),
    }


def _turn_and_pull(driver: Driver, style: Style, attempt: int) -> float:
    """Try ``attempt`` (from 0) at the door (see :func:`door`) from wherever it stands, each
    try taking the lever elsewhere along it; returns how far the lever was turned, rad."""
    env = driver.env
    data = env.sim.data
    latch = env.sim.model.joint_name2id(env.door.joints[1])
    hinge = env.sim.model.joint_name2id(env.door.joints[0])
    centre, axis = np.array(data.xanchor[latch]), np.array(data.xaxis[latch])
    hinge_point, hinge_axis = np.array(data.xanchor[hinge]), np.array(data.xaxis[hinge])
    latch_frame = np.array(data.body_xmat[env.object_body_ids["latch"]]).reshape(3, 3)
    along, up = latch_frame[:, 0], latch_frame[:, 2]
    # The grip site under the lever's centre line by what puts the upper pad at its top,
    # pointing into the door (turned by DOOR_APPROACH_YAW), closing vertically.
    radius = LEVER_GRASP_RADIUS + style.grasp_offset[0] + LEVER_RETRY_SHIFTS[attempt % 3]
    grasp = centre + radius * along - LEVER_OFFSET * axis
    grasp = grasp - (GRIPPER_STALL_GAP / 2 - LEVER_HALF_HEIGHT) * up
    facing = Rotation.from_matrix(np.column_stack([up, np.cross(axis, up), axis]))
    rotation = Rotation.from_rotvec((DOOR_APPROACH_YAW + style.yaw_jitter) * up) * facing
    approach = rotation.apply([0.0, 0.0, 1.0])
    quat = rotation.as_quat()
    driver.phase = "approach"
    driver.gripper = 0.0
    bow = style.bow if attempt == 0 else 0.0
    driver.move(grasp - 0.12 * approach, quat, 1.6, bow=bow, tolerance=Tolerance(0.003, 0.03, 60))
    _pause(driver, style)
    driver.phase = "pre-grasp"
    driver.move(
        grasp - 0.05 * approach, quat, 0.6, tolerance=Tolerance(0.002, 0.03, 40), keep_offset=True
    )
    driver.phase = "grasp"
    driver.move(grasp, quat, 0.6, tolerance=Tolerance(0.003, 0.05, 30), keep_offset=True)
    driver.grip(1.0, 0.6)
    driver.phase = "turn"
    driver.follow(*_rotated_about(driver, centre, axis, LEVER_TURN, 1.5), keep_offset=True)
    driver.wait(0.3)
    turned = float(data.qpos[env.handle_qpos_addr])
    driver.phase = "pull"
    driver.follow(
        *_rotated_about(driver, hinge_point, hinge_axis, DOOR_PULL, 2.0), keep_offset=True
    )
    driver.wait(0.5)
    return turned


def _rotated_about(
    driver: Driver, point: np.ndarray, axis: np.ndarray, angle: float, duration_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """The driver's goal pose turned about the line through ``point`` along ``axis`` by up to
    ``angle`` rad on a minimum-jerk profile over ``duration_s`` x speed: positions
    ``(n, 3)`` m and quaternions ``(n, 4)`` xyzw."""
    n_steps = max(1, int(round(duration_s * driver.speed * envs.CONTROL_FREQ)))
    turns = Rotation.from_rotvec(np.outer(angle * minimum_jerk(n_steps), axis))
    offset = driver.goal_pos - point
    positions = point + turns.apply(offset)
    quats = (turns * Rotation.from_quat(driver.goal_quat)).as_quat()
    return positions, quats


RECIPES: dict[str, Callable[[Driver, Style], dict]] = {"Lift": lift, "Stack": stack, "Door": door}

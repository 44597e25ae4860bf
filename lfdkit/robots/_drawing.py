"""What the drawing robots share: plane mapping, reach check, executing and path scoring.

A trajectory in dataset units is drawn on a plane in the arm's workspace. The plane frame has
its origin at ``origin`` (metres, world frame) and axes given by ``orientation_deg`` (roll,
pitch, yaw, extrinsic x-y-z, degrees): the dataset's x and y run along the plane's x and y
axes, and a 3D trajectory's third coordinate runs along the plane normal (the plane's z axis).
``scale`` gives metres per dataset unit, so ``world = origin + scale * R @ p``.

Every mapped point is checked against the UR5e's reach in the simulated cell
(:data:`UR5E_CELL`) before anything moves. The path is then timed for a maximum end-effector
speed and sampled at the control rate (:mod:`lfdkit.timing`), executed and scored; its figures
are drawn by :mod:`lfdkit.robots.figures`.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from lfdkit.budget import check_simulated_time
from lfdkit.errors import DataError
from lfdkit.plugin import Forward
from lfdkit.robots.base import Execution, Robot
from lfdkit.schema import Config, param
from lfdkit.timing import Timing, arc_length, interpolate, time_path

if TYPE_CHECKING:
    from lfdkit.plotting import ViewFrame

from lfdkit.types import Demonstration

#: ``placement=auto`` shrinks a drawing to at most this fraction of ``scale``: a task
#: farther out than that is refused (the reach check names it), not drawn ten times smaller.
MIN_PLACEMENT_SCALE = 0.1

#: The simulator's physics rate (robosuite's SIMULATION_TIMESTEP of 2 ms).
SIMULATION_HZ = 500


@dataclass(frozen=True)
class DrawingPlane:
    """A plane frame in the world.

    Attributes:
        origin: ``(3,)`` world position of the dataset origin, metres.
        rotation: ``(3, 3)`` columns are the plane's x axis, y axis and normal in the world.
        scale: metres per dataset unit.
    """

    origin: np.ndarray
    rotation: np.ndarray
    scale: float

    @classmethod
    def from_config(
        cls, origin: Sequence[float], orientation_deg: Sequence[float], scale: float
    ) -> DrawingPlane:
        from scipy.spatial.transform import Rotation  # imported on use: 0.1 s

        rotation = Rotation.from_euler("xyz", list(orientation_deg), degrees=True).as_matrix()
        return cls(np.asarray(origin, dtype=float), rotation, float(scale))

    @property
    def normal(self) -> np.ndarray:
        return self.rotation[:, 2]

    def to_world(self, positions: np.ndarray) -> np.ndarray:
        """``(n, 2)`` or ``(n, 3)`` dataset units -> ``(n, 3)`` metres, world frame."""
        positions = np.asarray(positions, dtype=float)
        if positions.ndim != 2 or positions.shape[1] not in (2, 3):
            raise DataError(
                f"a robot draws 2D or 3D trajectories; got positions of shape {positions.shape}"
            )
        if positions.shape[1] == 2:
            positions = np.column_stack([positions, np.zeros(len(positions))])
        return self.origin + self.scale * positions @ self.rotation.T

    def to_plane(self, world: np.ndarray) -> np.ndarray:
        """``(n, 3)`` world metres -> ``(n, 3)`` plane coordinates in dataset units."""
        return (np.asarray(world, dtype=float) - self.origin) @ self.rotation / self.scale


@dataclass(frozen=True)
class Workspace:
    """Where the pen can go.

    The pen is held perpendicular to the drawing plane, its tip ``pen_length`` from the flange.
    The flange must lie within ``max_reach`` of the shoulder and at least ``min_axis_distance``
    from the base's vertical axis (the wrist cannot pass over the base); the tip must stay
    above ``min_height`` (the table top plus a clearance).

    Attributes:
        shoulder: ``(3,)`` world position of the shoulder-lift joint, metres.
        max_reach, min_axis_distance, min_height, pen_length: metres.
    """

    shoulder: tuple[float, float, float]
    max_reach: float
    min_axis_distance: float
    min_height: float
    pen_length: float

    def problems(self, tips: np.ndarray, normal: np.ndarray) -> list[tuple[int, str]]:
        """``(index, reason)`` for the pen tips ``(n, 3)`` m that cannot be reached when the
        pen points along ``-normal``."""
        shoulder = np.asarray(self.shoulder)
        flanges = tips + self.pen_length * np.asarray(normal)
        reach = np.linalg.norm(flanges - shoulder, axis=1)
        axis = np.linalg.norm(flanges[:, :2] - shoulder[:2], axis=1)
        found = []
        for index in range(len(tips)):
            if reach[index] > self.max_reach:
                reason = (
                    f"its flange {reach[index]:.3f} m from the shoulder (reach {self.max_reach} m)"
                )
            elif axis[index] < self.min_axis_distance:
                reason = (
                    f"its flange {axis[index]:.3f} m from the base axis "
                    f"(at least {self.min_axis_distance} m)"
                )
            elif tips[index, 2] < self.min_height:
                reason = f"below the lowest pen height z = {self.min_height} m (table top)"
            else:
                continue
            found.append((index, reason))
        return found

    def check(self, tips: np.ndarray, normal: np.ndarray, robot: str, hint: str) -> None:
        """Raise :class:`DataError` naming the first unreachable pen tip of ``tips``."""
        found = self.problems(tips, normal)
        if not found:
            return
        index, reason = found[0]
        point = ", ".join(f"{c:.3f}" for c in tips[index])
        raise DataError(
            f"robot '{robot}': {len(found)} of {len(tips)} points are out of reach; point "
            f"{index} maps to world ({point}) m, {reason}. {hint}"
        )


#: Samples the executed and commanded paths are resampled to for their distance correlation
#: (its cost grows with the square of the samples; a long slow drawing has millions).
DCA_SAMPLES = 2000

#: Length of the pen on the UR5e's flange, metres.
PEN_LENGTH = 0.12

#: The simulated cell: the UR5e's shoulder where robosuite places it at a table's edge
#: (a test checks this against the simulator). The UR5e reaches 0.85 m; 0.80 m keeps the arm
#: away from full stretch. The table top is at z = 0.80 m; the pen tip keeps 2 mm above it.
UR5E_CELL = Workspace(
    shoulder=(-0.56, 0.0, 1.075),
    max_reach=0.80,
    min_axis_distance=0.15,
    min_height=0.802,
    pen_length=PEN_LENGTH,
)


def distance_to_polyline(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """``(n,)`` distance of each of ``points`` ``(n, d)`` to the polyline ``(m, d)``.

    Exact, in about ``n log m``: the nearest vertex bounds the distance from above, so only
    segments with an end within that bound plus the longest segment's length of the point can
    be nearer (found with a k-d tree of the vertices)."""
    from scipy.spatial import cKDTree

    starts, segments = polyline[:-1], np.diff(polyline, axis=0)
    lengths2 = np.maximum(np.sum(segments**2, axis=1), 1e-300)
    longest = float(np.sqrt(lengths2.max()))
    tree = cKDTree(polyline)
    nearest, _ = tree.query(points)
    out = np.empty(len(points))
    for k, vertices in enumerate(tree.query_ball_point(points, nearest + longest + 1e-12)):
        ends = np.asarray(vertices, dtype=int)
        candidates = np.unique(np.clip(np.concatenate([ends - 1, ends]), 0, len(segments) - 1))
        block = points[k] - starts[candidates]
        along = np.clip(np.sum(block * segments[candidates], axis=1) / lengths2[candidates], 0, 1)
        gaps = block - along[:, None] * segments[candidates]
        out[k] = np.sqrt(np.min(np.sum(gaps**2, axis=1)))
    return out


def compare_paths(commanded: np.ndarray, executed: np.ndarray) -> dict[str, float]:
    """Tracking scores of ``executed`` against ``commanded`` (both ``(n, 3)`` m, same instants).

    ``tracking_rms_mm`` / ``tracking_max_mm``: distance between the two at the same instant
    (lag counts). ``path_deviation_mm`` / ``path_deviation_max_mm``: distance of each executed
    point to the commanded path as a curve (lag does not count). ``dca``: distance correlation
    of the paired samples (1 for the same shape).
    """
    from lfdkit.metrics.trajectory import dca, resample_to

    tracking = np.linalg.norm(executed - commanded, axis=1)
    # Distance correlation holds (n, n) matrices: score the shape on at most DCA_SAMPLES.
    n_shape = min(len(commanded), DCA_SAMPLES)
    deviation = distance_to_polyline(executed, commanded)
    return {
        "tracking_rms_mm": 1000.0 * float(np.sqrt(np.mean(tracking**2))),
        "tracking_max_mm": 1000.0 * float(tracking.max()),
        "path_deviation_mm": 1000.0 * float(deviation.mean()),
        "path_deviation_max_mm": 1000.0 * float(deviation.max()),
        "dca": dca(resample_to(executed, n_shape), resample_to(commanded, n_shape)),
    }


@dataclass(frozen=True)
class DrawingConfig(Config):
    """The parameters every drawing robot (``kinematic``, ``ur5e``) shares."""

    origin: list[float] = param(
        (0.0, 0.0, 0.805), "world position (m) of the dataset origin on the plane"
    )
    orientation_deg: list[float] = param(
        (0.0, 0.0, 90.0), "roll, pitch, yaw (degrees, extrinsic x-y-z) of the plane frame"
    )
    scale: float = param(0.002, "metres per dataset unit", gt=0)
    max_speed: float = param(0.08, "largest pen speed, m/s", gt=0)
    max_acceleration: float = param(
        0.5, "largest tangential and centripetal pen acceleration, m/s^2", gt=0
    )
    timing: Timing = param(
        "max_speed",
        "max_speed: as fast as the limits allow (slower in bends); demonstration: the "
        "trajectory's own time stamps, slowed where they exceed max_speed",
    )
    control_freq: int = param(50, "waypoints per second; must divide the simulator's 500 Hz", ge=1)
    placement: Literal["auto", "fixed"] = param(
        "auto",
        "auto: a drawing (the task and the path expected) that would leave the arm's workspace "
        "is centred on origin and, if it must, shrunk until it fits (reported under "
        "robot.placement); fixed: origin and scale exactly as given",
    )

    def check(self) -> None:
        if len(self.origin) != 3 or len(self.orientation_deg) != 3:
            self.fail(
                "origin needs [x, y, z] metres and orientation_deg [roll, pitch, yaw] degrees; "
                f"got {list(self.origin)} and {list(self.orientation_deg)}"
            )
        if SIMULATION_HZ % self.control_freq:
            divisors = [f for f in range(1, SIMULATION_HZ + 1) if SIMULATION_HZ % f == 0]
            self.fail(
                f"control_freq must divide the simulator's {SIMULATION_HZ} Hz, one of "
                f"{divisors}; got {self.control_freq}"
            )


class DrawingRobot(Robot):
    """A robot that draws a trajectory on a plane and records the pen's path.

    Subclasses implement :meth:`_track`; everything before it (mapping, reach check, timing) and
    after it (scores, figures) is shared, so the ``kinematic`` robot tests the same code path as
    the simulated ``ur5e``. Parameters: :class:`DrawingConfig`.
    """

    workspace: Workspace = UR5E_CELL
    config: DrawingConfig

    def __init__(self, *args: Any, **params: Any) -> None:
        super().__init__(*args, **params)
        c = self.config
        self.plane = DrawingPlane.from_config(c.origin, c.orientation_deg, c.scale)

    max_speed: Forward[float] = Forward()
    max_acceleration: Forward[float] = Forward()
    timing: Forward[Timing] = Forward()
    control_freq: Forward[int] = Forward()

    def in_dataset_units(self, world: np.ndarray) -> np.ndarray:
        """World positions ``(n, 3)`` m in plane coordinates, dataset units."""
        return self.plane.to_plane(world)

    def place(self, points: np.ndarray, units: str) -> dict[str, Any]:
        """With ``placement=auto``, when ``points`` ``(n, 2 or 3)`` (dataset units: what the
        run will draw) do not all lie in the workspace, move the plane so that their middle
        maps to ``origin`` and, if that is not enough, lower the scale (down to
        :data:`MIN_PLACEMENT_SCALE` of it) until they do. Returns what changed (``moved``, ``scale``, ``origin``); ``{}`` when
        nothing did, or nothing fits (the reach check then names the point)."""
        if self.config.placement == "fixed" or len(points) == 0:
            return {}
        normal = self.plane.normal
        if not self.workspace.problems(self.plane.to_world(points), normal):
            return {}
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        centre = np.pad(centre, (0, 3 - len(centre)))
        origin = np.asarray(self.config.origin, dtype=float)
        for factor in (1.0, *np.geomspace(0.95, MIN_PLACEMENT_SCALE, 45)):
            scale = self.config.scale * float(factor)
            plane = DrawingPlane(
                origin - scale * self.plane.rotation @ centre, self.plane.rotation, scale
            )
            if not self.workspace.problems(plane.to_world(points), normal):
                self.plane = plane
                return {"moved": True, "scale": scale, "origin": plane.origin.tolist()}
        return {}

    def check_reach(self, positions: np.ndarray, units: str) -> np.ndarray:
        """``positions`` ``(n, 2 or 3)`` in dataset units mapped to the world ``(n, 3)`` m;
        :class:`DataError` naming the first one the pen cannot reach and the keys to change."""
        world = self.plane.to_world(positions)
        origin = ", ".join(f"{c:g}" for c in self.plane.origin)
        self.workspace.check(
            world,
            self.plane.normal,
            self.registry_name,
            f"Move robot.origin (now [{origin}]) towards the arm or lower robot.scale "
            f"(now {self.plane.scale:g} m per {units})"
            + (", or robot.placement=auto." if self.config.placement == "fixed" else "."),
        )
        return world

    def check_size(self, length_m: float, duration_s: float) -> None:
        """Refuse a path of ``length_m`` metres (its trajectory lasting ``duration_s``) that
        would take longer than :data:`lfdkit.budget.MAX_SIMULATED_S` at :attr:`max_speed`:
        before any waypoint is made (their number, and so the memory, grows with the time)."""
        seconds = length_m / self.max_speed
        if self.timing == "demonstration":
            seconds = max(seconds, duration_s)
        check_simulated_time(
            seconds, f"robot '{self.registry_name}'", "raise robot.max_speed or lower robot.scale"
        )

    def plan(self, trajectory: Demonstration) -> tuple[np.ndarray, np.ndarray]:
        """Map, check and time ``trajectory``: ``(times (m,) s, waypoints (m, 3) m, world)``."""
        world = self.plane.to_world(trajectory.positions)
        where = f" ({trajectory.source})" if trajectory.source else ""
        if arc_length(world)[-1] <= 0.0:
            raise DataError(f"robot '{self.registry_name}': the trajectory{where} has no length")
        self.check_reach(trajectory.positions, trajectory.units)
        self.check_size(arc_length(world)[-1], float(trajectory.times[-1] - trajectory.times[0]))
        return time_path(
            world,
            trajectory.times,
            self.control_freq,
            self.max_speed,
            self.max_acceleration,
            self.timing,
        )

    def execute(self, trajectory: Demonstration) -> Execution:
        """Draw ``trajectory`` (dataset units, 2D or 3D) and record the pen's path (m, world)."""
        times, commanded = self.plan(trajectory)
        executed, frames, info = self._track(times, commanded)
        scores = compare_paths(commanded, executed)
        return Execution(commanded, executed, times, frames, {**scores, **info})

    def on_trajectory(self, trajectory: Demonstration, execution: Execution) -> np.ndarray:
        """The executed path at ``trajectory``'s own samples, ``(n, d)`` in dataset units.

        Each sample of the trajectory is paired with where the pen was when the commanded path
        passed it (matched by distance along the path), so the path can be compared sample by
        sample with demonstrations like the learned trajectory is, whatever the robot's pace.
        """
        along_input = arc_length(self.plane.to_world(trajectory.positions))
        along_commanded = arc_length(execution.commanded)
        moving = np.concatenate([[True], np.diff(along_commanded) > 0])
        query = along_input * along_commanded[-1] / along_input[-1]
        executed = interpolate(query, along_commanded[moving], execution.executed[moving])
        return self.plane.to_plane(executed)[:, : trajectory.n_dims]

    def score_against(
        self, trajectory: Demonstration, execution: Execution, references: np.ndarray
    ) -> dict[str, float]:
        """Shape scores of the executed path against demonstrations ``(k, n, d)`` (dataset
        units), for the ``execution`` of ``trajectory``.

        Returns the means over the ``k`` references of ``demo_dca`` (distance correlation, 1 for
        the same shape) and ``demo_procrustes`` (residual after the best similarity alignment,
        0 for the same shape) of :meth:`on_trajectory`.
        """
        from lfdkit.metrics.trajectory import dca, procrustes

        executed = self.on_trajectory(trajectory, execution)
        return {
            "demo_dca": float(np.mean([dca(executed, ref) for ref in references])),
            "demo_procrustes": float(np.mean([procrustes(executed, ref) for ref in references])),
        }

    @abstractmethod
    def _track(
        self, times: np.ndarray, commanded: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray | None, dict[str, Any]]:
        """Follow ``commanded`` ``(m, 3)`` m at ``times`` ``(m,)``.

        Returns ``(executed (m, 3) m at the same instants, frames or None, info scalars)``.
        """

    def plot(self, execution: Execution, path: Path, frame: ViewFrame | None = None) -> list[Path]:
        """Draw the commanded and executed paths to ``path`` (a .png) and, with camera frames,
        a strip and a GIF beside it (:func:`lfdkit.robots.figures.plot_execution`). Returns
        the files written."""
        from lfdkit.robots.figures import plot_execution

        return plot_execution(self, execution, path, frame)

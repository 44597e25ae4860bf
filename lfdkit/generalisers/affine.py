"""Affine generalisation to a new start, goal and via-points (paper section 3.4, eq. 18-22).

An affine map of the plane has six degrees of freedom, fixed by three point pairs. Two are the
trajectory's start ``a`` and goal ``b``, sent to the new start ``a'`` and goal ``b'``. The third
is found as in the paper, with vector geometry instead of slopes so vertical and horizontal
chords work alike:

1. ``c`` is the trajectory point nearest the perpendicular bisector of ``a b`` (eq. 20). Write it
   as ``c = m + s e + h n`` with ``m`` the chord's midpoint, ``e`` the unit chord direction and
   ``n`` its left normal: ``|s|`` is the distance to the bisector, ``|h|`` to the chord line.
2. ``c' = m' + s' e' + h' n'`` in the new chord's frame: the same side of the new chord and of
   the new bisector, so the map keeps orientation (the determinant condition of eq. 21; no
   reflection can happen). With ``off_chord="kept"`` (the paper) ``s' = s`` and ``h' = h``; with
   ``off_chord="scaled"`` both are multiplied by ``|a'b'| / |ab|``, which makes the map a
   similarity: the shape is preserved at any size.
3. The 6x6 linear system of eq. 22 gives the map ``M``, applied to every point (eq. 18). In the
   two chord frames, measured from ``a`` and ``a'``, its solution has a closed form (no
   translation, and ``[[k, s (k_h - k) / h], [0, k_h]]`` with ``k = |a'b'| / |ab|`` and ``k_h``
   the factor of ``h``, 1 or ``k``), which :func:`fit_affine` uses: neither the distance of the
   data from the origin nor rounding can move the start or flip the map's orientation, and a
   map costs a few operations on the trajectory (:func:`solve_eq22` is the general system,
   which the tests check it against).

In 3D the trajectory must lie in a plane (after ``svd_plane``, mapped back to dataset units).
The new plane contains the new chord and is tilted as little as possible from the old one; the
2D construction runs in plane coordinates and any residual out-of-plane offset is carried along
the new normal (scaled like ``h``).

Via-points split the trajectory at the points nearest to them on the start-goal generalisation
(in order); each piece gets its own map from its end points to the neighbouring anchors, so the
pieces join continuously and the result passes through every via-point.

Degenerate input:

* a trajectory whose start equals its goal (a closed curve) has no chord: if the new start also
  equals the new goal it is translated there (documented fallback); otherwise no affine map can
  pull start and goal apart and a DataError says so (add via-points to open the curve);
* a new start equal to the new goal for an open trajectory raises a ConfigError;
* if the third point lies on the chord (a straight-line trajectory; eq. 22 is then singular)
  the map uses a virtual third point on the bisector at half a chord length from the chord,
  the limit of eq. 21 as ``s -> 0``; for points on the chord line the result is exact, since
  every affine map through the two point pairs agrees there;
* a third point just off the chord (a nearly straight trajectory) is used as it is; in ``kept``
  mode the map then shears along the new chord by ``s (1 - k) / h`` (``k``: the ratio of chord
  lengths), which can reach 1e13, and start and goal are exact only to that map's rounding,
  about ``1e-16 |M| |ab|``; ``scaled`` mode does not shear;
* a via-point equal to its predecessor, or a NaN coordinate, raises a ConfigError.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from lfdkit.errors import ConfigError, DataError
from lfdkit.generalisers._points import via_point_indices
from lfdkit.generalisers.base import Generaliser
from lfdkit.registry import GENERALISERS
from lfdkit.schema import Config, param
from lfdkit.task import Task
from lfdkit.types import Demonstration, DemoSet, positions_usable

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation

#: Relative size (of the trajectory's extent) under which a length counts as zero.
_TOLERANCE = 1e-9


@dataclass(frozen=True)
class AffineMap:
    """``p' = image + linear @ (p - anchor)`` for points ``p`` of shape ``(n_dims,)`` (eq. 18).

    The map is anchored at the trajectory's start (``anchor``, sent to ``image``) rather than at
    the origin, so it stays exact for data far from the origin: ``linear @ p + offset`` would
    cancel two large terms at the start of a trajectory recorded a kilometre away.

    Attributes:
        linear: ``(n_dims, n_dims)`` matrix, positive determinant.
        anchor: ``(n_dims,)`` the fitted points' start, dataset units.
        image: ``(n_dims,)`` where ``anchor`` goes, dataset units.
        third_point: index of the third point ``c`` in the fitted points, ``-1`` when the virtual
            point on the bisector was used, ``-2`` for the translation of a closed curve.
        determinant: ``det(linear)``, from the chord frames where it is exact (a nearly straight
            trajectory in ``kept`` mode shears so strongly that ``np.linalg.det(linear)`` is
            rounding noise of either sign).
    """

    linear: np.ndarray
    anchor: np.ndarray
    image: np.ndarray
    third_point: int
    determinant: float

    def apply(self, positions: np.ndarray) -> np.ndarray:
        """Map ``(n_points, n_dims)`` positions."""
        mapped = (positions - self.anchor) @ self.linear.T
        mapped += self.image
        return mapped


def solve_eq22(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The 2D affine map sending three points to three others (paper eq. 22).

    Args:
        source: ``(3, 2)`` points ``a, b, c``, not collinear.
        target: ``(3, 2)`` points ``a', b', c'``.

    Returns:
        ``(2, 3)`` matrix ``[[M00, M01, M02], [M10, M11, M12]]``.
    """
    system = np.zeros((6, 6))
    system[0::2, 0:2] = source
    system[0::2, 2] = 1.0
    system[1::2, 3:5] = source
    system[1::2, 5] = 1.0
    return np.linalg.solve(system, target.reshape(-1)).reshape(2, 3)


def plane_normal(positions: np.ndarray) -> np.ndarray:
    """Unit normal ``(3,)`` of the best-fitting plane (least singular direction, eq. 10)."""
    centred = positions - positions.mean(axis=0)
    return np.linalg.svd(centred, full_matrices=False)[2][-1]


def _left_normal(direction: np.ndarray) -> np.ndarray:
    return np.array([-direction[1], direction[0]])


def _tilted_normal(normal: np.ndarray, chord: np.ndarray, new_chord: np.ndarray) -> np.ndarray:
    """Normal of the plane through ``new_chord`` closest to the plane with ``normal``.

    All arguments are unit ``(3,)`` vectors and ``normal`` is orthogonal to ``chord``. When the
    new chord is along the old normal, the old plane is turned by the smallest rotation taking
    ``chord`` to ``new_chord`` instead.
    """
    projected = normal - (normal @ new_chord) * new_chord
    length = math.sqrt(projected @ projected)  # np.linalg.norm's sum, without its overhead
    if length > 1e-6:
        return projected / length
    axis = np.cross(chord, new_chord)
    sine, cosine = np.linalg.norm(axis), chord @ new_chord
    axis = axis / sine
    return normal * cosine + np.cross(axis, normal) * sine + axis * (axis @ normal) * (1 - cosine)


def fit_affine(
    points: np.ndarray,
    start: np.ndarray,
    goal: np.ndarray,
    off_chord: Literal["kept", "scaled"] | None = None,
    normal: np.ndarray | None = None,
) -> AffineMap:
    """The map sending ``points[0]`` to ``start`` and ``points[-1]`` to ``goal`` (eq. 19-22).

    Args:
        points: ``(n_points, n_dims)`` trajectory, 2D or planar 3D, dataset units.
        start, goal: ``(n_dims,)`` new end points, same units.
        off_chord: ``"kept"`` (paper) or ``"scaled"`` (similarity), see the module docstring;
            ``None``: the ``affine`` generaliser's default (:class:`AffineConfig`).
        normal: for 3D, the unit normal of the trajectory's plane (:func:`plane_normal`).
    """
    if off_chord is None:
        off_chord = DEFAULT_OFF_CHORD
    a = points[0]
    relative = points - a  # every length below is measured from the start: no offset left
    chord, new_chord = relative[-1], goal - start
    length, new_length = math.hypot(*chord.tolist()), math.hypot(*new_chord.tolist())
    extent = max(float(relative.max()), -float(relative.min()), 1e-300)  # the trajectory's size
    if length <= _TOLERANCE * extent:
        if new_length <= _TOLERANCE * extent:
            return AffineMap(np.eye(points.shape[1]), a, start, -2, 1.0)
        raise DataError(
            f"the trajectory (or its piece between via-points) starts and ends at the same point "
            f"{a.tolist()} (a closed curve), "
            "so no affine map can send its start and goal to different points "
            f"{start.tolist()} and {goal.tolist()}; give start == goal to move the curve, or "
            "add a via-point to open it"
        )
    if new_length <= _TOLERANCE * extent:
        raise ConfigError(
            f"generaliser 'affine': start {start.tolist()} equals goal {goal.tolist()} but the "
            "trajectory's own start and goal differ; an affine map would collapse it. "
            "Give distinct start and goal"
        )
    frames = ChordFrames.of(chord / length, new_chord / new_length, normal)
    along = relative @ frames.direction
    along -= length / 2  # signed distance from the perpendicular bisector
    third = int(np.abs(along).argmin())  # eq. 20: nearest the perpendicular bisector
    s, h = float(along[third]), float(relative[third] @ frames.side)
    if abs(h) <= _TOLERANCE * extent:
        third, s, h = -1, 0.0, length / 2
    ratio = new_length / length
    scale = 1.0 if off_chord == "kept" else ratio
    # a, b, c = (0, 0), (length, 0), (length / 2 + s, h) in the chord frame (direction, side)
    # from a go to a', b', c' = (0, 0), (new_length, 0), (new_length / 2 + scale s, scale h)
    # (eq. 21) in the new chord's frame from a': eq. 22's solution there is the upper
    # triangular [[ratio, shear], [0, scale]] and no translation. As |s| <= length / 2, the
    # shear is at most |h| / length or length / |h| <= 1 / _TOLERANCE; the map never reflects.
    shear = s * (scale - ratio) / h
    determinant = ratio * scale
    if frames.normal is not None:
        determinant *= scale
    return AffineMap(frames.linear(ratio, scale, shear), a, start, third, determinant)


@dataclass(frozen=True)
class ChordFrames:
    """The frames of a chord and of the new chord it is mapped to (eq. 21), unit vectors.

    ``direction`` runs along the chord and ``side`` is its left normal (2D) or ``normal x
    direction`` (3D, ``normal`` the plane's, made normal to the chord); the ``new_*`` axes are
    the new chord's, in 3D in the plane through it tilted as little as possible from the old
    one (:func:`_tilted_normal`). :func:`fit_affine` and :func:`similarity_about` build their
    maps with :meth:`linear`.
    """

    direction: np.ndarray
    side: np.ndarray
    new_direction: np.ndarray
    new_side: np.ndarray
    normal: np.ndarray | None = None
    new_normal: np.ndarray | None = None

    @classmethod
    def of(
        cls, direction: np.ndarray, new_direction: np.ndarray, normal: np.ndarray | None = None
    ) -> ChordFrames:
        """The frames of the unit chords ``direction`` and ``new_direction`` (2- or
        3-vectors); a 3D chord needs ``normal``, a vector not along it."""
        if normal is None:
            return cls(
                direction, _left_normal(direction), new_direction, _left_normal(new_direction)
            )
        normal = normal - (normal @ direction) * direction
        normal = normal / math.sqrt(normal @ normal)
        new_normal = _tilted_normal(normal, direction, new_direction)
        side, new_side = _cross(normal, direction), _cross(new_normal, new_direction)
        return cls(direction, side, new_direction, new_side, normal, new_normal)

    def linear(self, along: float, across: float, shear: float = 0.0) -> np.ndarray:
        """The ``(n_dims, n_dims)`` linear map sending the chord frame onto the new one:
        ``direction`` to ``along`` times the new direction, ``side`` (and ``normal``) to
        ``across`` times the new ones, plus ``shear`` times the side onto the new direction
        (eq. 22 solved in the chord frames). ``along == across`` and no shear: a similarity."""
        terms = [(along, self.new_direction, self.direction)]
        if shear:  # a term of zeros changes no sum: left out, as in every similarity
            terms.append((shear, self.new_direction, self.side))
        terms.append((across, self.new_side, self.side))
        if self.normal is not None and self.new_normal is not None:
            terms.append((across, self.new_normal, self.normal))
        return _outer_sum(terms)


def similarity_about(pivot: np.ndarray, end: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The ``(3, 3)`` linear part ``k R`` of the similarity fixing ``pivot`` that sends ``end``
    to ``goal`` (all ``(3,)``, ``end`` and ``goal`` away from ``pivot``): ``R`` the least
    rotation turning ``end - pivot`` towards ``goal - pivot`` (about their cross product), ``k``
    the ratio of their lengths.

    It is :func:`fit_affine`'s ``off_chord=scaled`` map from ``pivot`` with the plane normal
    to both chords (:class:`ChordFrames`), without the search for a third point, which a
    similarity does not need: the online re-planner calls it every control tick.
    """
    chord, new_chord = end - pivot, goal - pivot
    length, new_length = math.hypot(*chord.tolist()), math.hypot(*new_chord.tolist())
    direction, new_direction = chord / length, new_chord / new_length
    axis = _cross(direction, new_direction)
    if axis @ axis < 1e-24:  # (anti-)parallel chords: about any axis normal to the chord
        axis = _cross(direction, np.eye(3)[0 if abs(direction[0]) < 0.9 else 1])
    ratio = new_length / length
    return ChordFrames.of(direction, new_direction, axis).linear(ratio, ratio)


def _cross(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """``np.cross`` of two ``(3,)`` vectors, the same operations in Python floats: numpy's
    costs 30 times as much on vectors this small (the re-planner builds frames every tick)."""
    (ax, ay, az), (bx, by, bz) = first.tolist(), second.tolist()
    return np.array([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx])


def _outer_sum(terms: list[tuple[float, np.ndarray, np.ndarray]]) -> np.ndarray:
    """``sum(weight * np.outer(new, old))`` over ``terms`` of 2- or 3-vectors, in Python floats:
    numpy's overhead per call on vectors this small would cost more than mapping 1000 points."""
    lists = [(weight, new.tolist(), old.tolist()) for weight, new, old in terms]
    size = range(len(lists[0][1]))
    return np.array(
        [[sum(w * new[i] * old[j] for w, new, old in lists) for j in size] for i in size]
    )


@dataclass(frozen=True)
class AffineConfig(Config):
    off_chord: Literal["kept", "scaled"] = param(
        "scaled",
        "how the third point's distance from the chord follows the chord's length: scaled "
        "with it (a similarity map: the shape is kept at any size), or kept as eq. 21 reads",
    )


#: :func:`fit_affine`'s default, the generaliser's (one source: :class:`AffineConfig`).
DEFAULT_OFF_CHORD = AffineConfig().off_chord


@GENERALISERS.register("affine", AffineConfig)
class AffineGeneraliser(Generaliser):
    """Generalise by an affine map of the whole trajectory, piecewise between via-points
    (parameters: :class:`AffineConfig`)."""

    config: AffineConfig
    dims = (2, 3)

    def __init__(self, *args: Any, **params: Any) -> None:
        super().__init__(*args, **params)
        #: The last call's maps, one per piece between start, via-points and goal.
        self.maps: list[AffineMap] = []
        #: The last call's pieces: ``(first, last)`` sample of each map in :attr:`maps`.
        self.pieces: list[tuple[int, int]] = []

    def adapt(
        self, trajectory: Demonstration, task: Task, demos: DemoSet | None = None
    ) -> Demonstration:
        """``trajectory`` mapped to run from ``task.start`` through its via-points (visited in
        order) to ``task.goal``, all in dataset units; ``demos`` unused (the method is
        geometric). Returns the generalised trajectory with the same time stamps.

        ``trajectory`` is 2D or planar 3D, ``(n_points, n_dims)`` in dataset units.
        """
        positions, n_dims = trajectory.positions, trajectory.n_dims
        if n_dims not in (2, 3):
            raise DataError(
                f"generaliser 'affine' works on 2D or planar 3D trajectories, got {n_dims}D; "
                "add an 'svd_plane' filter or pick another generaliser"
            )
        start, goal, via = task.start, task.goal, task.via_points
        normal = plane_normal(positions) if n_dims == 3 else None
        try:
            whole = fit_affine(positions, start, goal, self.config.off_chord, normal)
        except DataError:
            if not via:
                raise
            # A closed curve opened by via-points: the pieces between them are open and get maps
            # of their own; the curve moved to the start only places the via-points on it.
            whole = AffineMap(np.eye(n_dims), positions[0], start, -2, 1.0)
        generalised = whole.apply(positions)
        maps, pieces = [whole], [(0, len(positions) - 1)]
        if via:
            bounds = [0, *via_point_indices(generalised, via).tolist(), len(positions) - 1]
            anchors = [start, *via, goal]
            maps, pieces = [], []
            for j in range(len(anchors) - 1):
                piece = positions[bounds[j] : bounds[j + 1] + 1]
                piece_map = fit_affine(
                    piece, anchors[j], anchors[j + 1], self.config.off_chord, normal
                )
                generalised[bounds[j] : bounds[j + 1] + 1] = piece_map.apply(piece)
                maps.append(piece_map)
                pieces.append((bounds[j], bounds[j + 1]))
        self.maps, self.pieces = maps, pieces
        if not positions_usable(generalised):  # the full checks, and their error
            return trajectory.with_positions(generalised)
        # float64 positions in range and the trajectory's own (checked) time stamps
        return Demonstration.trusted(
            generalised, trajectory.times, trajectory.label, trajectory.units, trajectory.source
        )

    def turns(self, n_points: int) -> Rotation | None:
        """The rotation part of each piece's linear map (polar decomposition, the nearest
        rotation to it) at its samples, for 3D trajectories; the identity (``None``) in 2D."""
        if not self.maps or self.maps[0].linear.shape != (3, 3):
            return None
        from scipy.linalg import polar
        from scipy.spatial.transform import Rotation

        matrices = np.empty((n_points, 3, 3))
        for piece_map, (first, last) in zip(self.maps, self.pieces, strict=True):
            matrices[first : last + 1] = polar(piece_map.linear)[0]
        return Rotation.from_matrix(matrices)

    def report(self) -> dict[str, Any]:
        """The last call's pieces, first third-point index, virtual points and smallest det."""
        if not self.maps:
            return {"off_chord": self.config.off_chord}
        return {
            "off_chord": self.config.off_chord,
            "n_pieces": len(self.maps),
            "third_point_index": self.maps[0].third_point,
            "virtual_third_points": sum(m.third_point == -1 for m in self.maps),
            "min_det": float(min(m.determinant for m in self.maps)),
        }

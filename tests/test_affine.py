"""The affine generaliser (paper eq. 18-22) on LASA shapes."""

from __future__ import annotations

import numpy as np
import pytest

from lfdkit.datasets.lasa import LasaDataset
from lfdkit.errors import ConfigError, DataError
from lfdkit.generalisers._points import via_point_indices
from lfdkit.generalisers.affine import AffineGeneraliser, fit_affine, solve_eq22
from lfdkit.metrics.trajectory import dca, procrustes
from lfdkit.registry import GENERALISERS
from lfdkit.task import Task
from lfdkit.types import Demonstration


def rotation(angle_deg: float) -> np.ndarray:
    angle = np.deg2rad(angle_deg)
    return np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])


def signed_area(positions: np.ndarray) -> float:
    """Shoelace area of the polygon closed by the chord (orientation of a 2D curve)."""
    x, y = positions[:, 0], positions[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


@pytest.fixture(scope="module")
def shapes() -> dict[str, Demonstration]:
    demos = LasaDataset(shape=["Sshape", "Angle", "GShape", "Multi_Models_3"], demos=[0]).load()
    return {d.label: d for d in demos}


@pytest.fixture(scope="module")
def sshape(shapes: dict[str, Demonstration]) -> Demonstration:
    return shapes["Sshape"]


def test_eq22_solves_a_known_affine_map(sshape: Demonstration) -> None:
    linear = np.array([[1.3, 0.4], [-0.2, 0.9]])
    offset = np.array([5.0, -3.0])
    source = sshape.positions[[0, 400, 999]]
    matrix = solve_eq22(source, source @ linear.T + offset)
    np.testing.assert_allclose(matrix[:, :2], linear, atol=1e-12)
    np.testing.assert_allclose(matrix[:, 2], offset, atol=1e-10)


@pytest.mark.parametrize("off_chord", ["kept", "scaled"])
def test_rigid_motion_is_recovered_in_both_modes(sshape: Demonstration, off_chord: str) -> None:
    linear, offset = rotation(40.0), np.array([120.0, -35.0])
    expected = sshape.positions @ linear.T + offset
    result = AffineGeneraliser(off_chord).generalise(sshape, Task(expected[0], expected[-1]))
    np.testing.assert_allclose(result.positions, expected, atol=1e-9)
    np.testing.assert_array_equal(result.times, sshape.times)


def test_similarity_mode_recovers_a_similarity_and_keeps_the_shape(sshape: Demonstration) -> None:
    linear, offset = 2.5 * rotation(-110.0), np.array([-300.0, 80.0])
    expected = sshape.positions @ linear.T + offset
    result = AffineGeneraliser(off_chord="scaled").generalise(
        sshape, Task(expected[0], expected[-1])
    )
    np.testing.assert_allclose(result.positions, expected, atol=1e-9)
    assert procrustes(result.positions, sshape.positions) < 1e-12
    assert dca(result.positions[::10], sshape.positions[::10]) == pytest.approx(1.0, abs=1e-12)


def test_kept_mode_keeps_eq21_distances(shapes: dict[str, Demonstration]) -> None:
    """c' is as far from the new chord and bisector as c from the old ones, same sides."""
    generaliser = AffineGeneraliser(off_chord="kept")
    for trajectory in shapes.values():
        points = trajectory.positions
        start, goal = np.array([10.0, 40.0]), np.array([-90.0, -25.0])
        result = generaliser.generalise(trajectory, Task(start, goal)).positions
        third = generaliser.report()["third_point_index"]
        assert third >= 0

        def chord_coordinates(p, a, b):
            direction = (b - a) / np.linalg.norm(b - a)
            normal = np.array([-direction[1], direction[0]])
            return (p - (a + b) / 2) @ direction, (p - (a + b) / 2) @ normal

        old = chord_coordinates(points[third], points[0], points[-1])
        new = chord_coordinates(result[third], start, goal)
        np.testing.assert_allclose(new, old, atol=1e-9)
        np.testing.assert_allclose(result[[0, -1]], [start, goal], atol=1e-9)


def test_kept_mode_stretches_only_along_the_chord(sshape: Demonstration) -> None:
    """Doubling the chord length is not a similarity: the shape is sheared/stretched."""
    points = sshape.positions
    goal = points[0] + 2.0 * (points[-1] - points[0])
    result = AffineGeneraliser(off_chord="kept").generalise(sshape, Task(points[0], goal)).positions
    scaled = (
        AffineGeneraliser(off_chord="scaled").generalise(sshape, Task(points[0], goal)).positions
    )
    assert procrustes(result, points) > 0.1
    assert procrustes(scaled, points) < 1e-12
    np.testing.assert_allclose(scaled, points[0] + 2.0 * (points - points[0]), atol=1e-9)


@pytest.mark.parametrize(
    ("start", "goal"),
    [
        ([0.0, 0.0], [0.0, 80.0]),  # vertical chord, upwards
        ([5.0, 60.0], [5.0, -20.0]),  # vertical, downwards
        ([-40.0, 7.0], [60.0, 7.0]),  # horizontal
        ([30.0, -7.0], [-60.0, -7.0]),  # horizontal, reversed
    ],
)
@pytest.mark.parametrize("off_chord", ["kept", "scaled"])
def test_vertical_and_horizontal_chords(
    shapes: dict[str, Demonstration], start: list, goal: list, off_chord: str
) -> None:
    # Angle's own chord turned vertical: the slope of eq. 19 would be infinite.
    angle = shapes["Angle"]
    chord = angle.positions[-1] - angle.positions[0]
    turn = rotation(90.0 - np.rad2deg(np.arctan2(chord[1], chord[0])))
    vertical = angle.with_positions(angle.positions @ turn.T)
    assert abs(vertical.positions[-1, 0] - vertical.positions[0, 0]) < 1e-9
    generaliser = AffineGeneraliser(off_chord)
    for trajectory in (vertical, shapes["GShape"]):
        result = generaliser.generalise(trajectory, Task(np.array(start), np.array(goal))).positions
        np.testing.assert_allclose(result[[0, -1]], [start, goal], atol=1e-9)
        assert generaliser.report()["min_det"] > 0
        assert np.sign(signed_area(result)) == np.sign(signed_area(trajectory.positions))
        assert np.all(np.isfinite(result))


def test_no_reflection_for_any_start_and_goal(sshape: Demonstration) -> None:
    rng = np.random.default_rng(0)
    original_area = signed_area(sshape.positions)
    for _ in range(50):
        start, goal = rng.uniform(-200, 200, size=(2, 2))
        generaliser = AffineGeneraliser(str(rng.choice(["kept", "scaled"])))
        result = generaliser.generalise(sshape, Task(start, goal)).positions
        assert generaliser.report()["min_det"] > 0
        assert np.sign(signed_area(result)) == np.sign(original_area)
    # Swapping start and goal is a half turn, not a mirror image.
    points = sshape.positions
    swapped = (
        AffineGeneraliser(off_chord="kept")
        .generalise(sshape, Task(points[-1], points[0]))
        .positions
    )
    centre = (points[0] + points[-1]) / 2
    np.testing.assert_allclose(swapped, 2 * centre - points, atol=1e-9)


def test_via_points_are_hit_in_order_and_pieces_join(sshape: Demonstration) -> None:
    start, goal = np.array([0.0, 0.0]), np.array([100.0, 20.0])
    via = [np.array([30.0, 45.0]), np.array([70.0, -10.0])]
    generaliser = AffineGeneraliser(off_chord="kept")
    result = generaliser.generalise(sshape, Task(start, goal, via)).positions
    assert generaliser.report()["n_pieces"] == 3
    hits = [int(np.argmin(np.linalg.norm(result - v, axis=1))) for v in via]
    assert hits[0] < hits[1]
    for hit, v in zip(hits, via, strict=True):
        np.testing.assert_allclose(result[hit], v, atol=1e-9)
    np.testing.assert_allclose(result[[0, -1]], [start, goal], atol=1e-9)
    # Continuity: adjacent pieces' maps agree at the join, so no step jumps there.
    bounds = [0, *hits, len(result) - 1]
    anchors = [start, *via, goal]
    maps = [
        fit_affine(
            sshape.positions[bounds[j] : bounds[j + 1] + 1], anchors[j], anchors[j + 1], "kept"
        )
        for j in range(3)
    ]
    for j in range(3):
        piece = sshape.positions[bounds[j] : bounds[j + 1] + 1]
        np.testing.assert_allclose(
            result[bounds[j] : bounds[j + 1] + 1], maps[j].apply(piece), atol=1e-9
        )
    for j, hit in enumerate(hits):
        join = sshape.positions[hit : hit + 1]
        np.testing.assert_allclose(maps[j].apply(join), maps[j + 1].apply(join), atol=1e-9)
    steps = np.linalg.norm(np.diff(result, axis=0), axis=1)
    for hit in hits:
        assert 0.5 < steps[hit - 1] / steps[hit - 2] < 2 and 0.5 < steps[hit] / steps[hit + 1] < 2


def test_via_point_indices_minimise_the_ordered_distance_sum() -> None:
    rng = np.random.default_rng(3)
    curve = np.cumsum(rng.normal(size=(30, 2)), axis=0)
    via = list(rng.normal(scale=3.0, size=(3, 2)))
    indices = via_point_indices(curve, via)
    distances = np.linalg.norm(curve[None] - np.stack(via)[:, None], axis=2)
    best = min(
        (distances[0, i] + distances[1, j] + distances[2, k], [i, j, k])
        for i in range(1, 29)
        for j in range(i + 1, 29)
        for k in range(j + 1, 29)
    )
    assert indices.tolist() == best[1]
    # Ends are reserved for start and goal; each via-point gets its own index.
    line = np.stack([np.linspace(0, 99, 100), np.zeros(100)], axis=1)
    assert via_point_indices(line, [np.array([-5.0, 0.0])]).tolist() == [1]
    assert via_point_indices(line, [np.array([40.3, 1.0])] * 2).tolist() == [40, 41]


def planar_3d(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The 2D curve placed in a tilted plane of 3D space, and that plane's rotation."""
    tilt = np.array(
        [[1.0, 0.0, 0.0], [0.0, np.cos(0.7), -np.sin(0.7)], [0, np.sin(0.7), np.cos(0.7)]]
    )
    turn = np.array(
        [[np.cos(0.3), 0.0, np.sin(0.3)], [0.0, 1.0, 0.0], [-np.sin(0.3), 0, np.cos(0.3)]]
    )
    frame = turn @ tilt
    lifted = np.c_[positions, np.zeros(len(positions))] @ frame.T + np.array([0.4, -0.2, 0.9])
    return lifted, frame


def test_planar_3d_trajectory_generalises_to_3d_start_and_goal(sshape: Demonstration) -> None:
    lifted, frame = planar_3d(sshape.positions / 100.0)  # metres
    trajectory = Demonstration(lifted, sshape.times, units="m")
    start, goal = np.array([0.1, 0.5, 0.2]), np.array([0.6, 0.1, 0.3])
    for off_chord in ("kept", "scaled"):
        generaliser = AffineGeneraliser(off_chord)
        result = generaliser.generalise(trajectory, Task(start, goal)).positions
        np.testing.assert_allclose(result[[0, -1]], [start, goal], atol=1e-12)
        singular = np.linalg.svd(result - result.mean(0), compute_uv=False)
        assert singular[-1] < 1e-10 * singular[0]  # still planar
        assert generaliser.report()["min_det"] > 0
    assert procrustes(result, lifted) < 1e-10  # "scaled" is a similarity in 3D too
    # A rigid motion of the plane is recovered exactly in 3D as in 2D.
    motion = frame @ np.c_[np.r_[rotation(25.0), [[0, 0]]], [0, 0, 1]] @ frame.T
    moved = lifted @ motion.T + np.array([0.3, 0.0, -0.1])
    result = (
        AffineGeneraliser(off_chord="kept")
        .generalise(trajectory, Task(moved[0], moved[-1]))
        .positions
    )
    np.testing.assert_allclose(result, moved, atol=1e-12)


def test_3d_chord_along_the_old_normal(sshape: Demonstration) -> None:
    lifted, frame = planar_3d(sshape.positions / 100.0)
    trajectory = Demonstration(lifted, sshape.times, units="m")
    start = np.array([0.2, 0.2, 0.2])
    goal = start + 0.5 * frame[:, 2]  # along the plane's normal
    result = (
        AffineGeneraliser(off_chord="scaled").generalise(trajectory, Task(start, goal)).positions
    )
    np.testing.assert_allclose(result[[0, -1]], [start, goal], atol=1e-12)
    assert procrustes(result, lifted) < 1e-10


def closed_curve(sshape: Demonstration) -> Demonstration:
    loop = np.r_[sshape.positions, sshape.positions[-2::-1] + [0.0, 5.0]]
    loop[-1] = loop[0]
    return Demonstration.from_positions(loop)


def test_closed_curve_is_translated_when_start_equals_goal(sshape: Demonstration) -> None:
    loop = closed_curve(sshape)
    target = np.array([12.0, -4.0])
    result = AffineGeneraliser().generalise(loop, Task(target, target)).positions
    np.testing.assert_allclose(result, loop.positions + target - loop.positions[0], atol=1e-12)


def test_closed_curve_cannot_be_opened_without_via_points(sshape: Demonstration) -> None:
    loop = closed_curve(sshape)
    with pytest.raises(DataError, match="closed curve"):
        AffineGeneraliser().generalise(loop, Task(np.array([0.0, 0.0]), np.array([10.0, 0.0])))
    # With a via-point each piece is open again and the loop is reshaped through it.
    via = np.array([-20.0, 30.0])
    result = AffineGeneraliser().generalise(loop, Task(np.zeros(2), np.zeros(2), [via])).positions
    assert np.min(np.linalg.norm(result - via, axis=1)) < 1e-9
    np.testing.assert_allclose(result[[0, -1]], np.zeros((2, 2)), atol=1e-9)
    # A via-point also opens it towards a goal away from the start, as the error advises.
    start, goal = np.array([5.0, -5.0]), np.array([40.0, 10.0])
    opened = AffineGeneraliser().generalise(loop, Task(start, goal, [via])).positions
    assert np.min(np.linalg.norm(opened - via, axis=1)) < 1e-9
    np.testing.assert_allclose(opened[[0, -1]], [start, goal], atol=1e-9)
    assert np.all(np.isfinite(opened))


def test_straight_line_uses_the_virtual_third_point() -> None:
    line = Demonstration.from_positions(np.linspace([0.0, 0.0], [10.0, 5.0], 200))
    start, goal = np.array([3.0, 3.0]), np.array([3.0, -7.0])
    generaliser = AffineGeneraliser(off_chord="kept")
    result = generaliser.generalise(line, Task(start, goal)).positions
    assert generaliser.report()["virtual_third_points"] == 1
    np.testing.assert_allclose(result, np.linspace(start, goal, 200), atol=1e-12)


def test_open_trajectory_with_start_equal_goal_is_refused(sshape: Demonstration) -> None:
    with pytest.raises(ConfigError, match="equals goal"):
        AffineGeneraliser().generalise(sshape, Task(np.array([1.0, 1.0]), np.array([1.0, 1.0])))


def test_repeated_via_point_is_refused(sshape: Demonstration) -> None:
    via = [np.array([5.0, 5.0]), np.array([5.0, 5.0])]
    with pytest.raises(ConfigError, match=r"via_points\[1\].*repeats via_points\[0\]"):
        AffineGeneraliser().generalise(sshape, Task(np.zeros(2), np.array([50.0, 0.0]), via))
    with pytest.raises(ConfigError, match="repeats start"):
        AffineGeneraliser().generalise(sshape, Task(np.zeros(2), np.ones(2), [np.zeros(2)]))


@pytest.mark.parametrize(
    ("start", "goal", "message"),
    [
        ([np.nan, 0.0], [1.0, 1.0], "start .* NaN"),
        ([0.0, 0.0], [1.0, np.inf], "goal .* NaN or inf"),
        ([0.0, 0.0, 0.0], [1.0, 1.0], "start has 3 coordinates"),
        ("here", [1.0, 1.0], "not a list of numbers"),
    ],
)
def test_bad_start_or_goal_is_named(sshape: Demonstration, start, goal, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        AffineGeneraliser().generalise(sshape, Task(start, goal))
    with pytest.raises(ConfigError, match=r"via_points\[0\] .* NaN"):
        AffineGeneraliser().generalise(sshape, Task(np.zeros(2), np.ones(2), [[np.nan, 1.0]]))


def test_four_dimensional_trajectory_is_refused() -> None:
    trajectory = Demonstration.from_positions(np.random.default_rng(0).normal(size=(20, 4)))
    with pytest.raises(DataError, match="2D or planar 3D"):
        AffineGeneraliser().generalise(trajectory, Task(np.zeros(4), np.ones(4)))


def test_built_from_the_registry_with_a_checked_option() -> None:
    assert GENERALISERS.build("affine", {"off_chord": "scaled"}).off_chord == "scaled"
    with pytest.raises(ConfigError, match="off_chord"):
        GENERALISERS.build("affine", {"off_chord": "stretched"})


@pytest.mark.parametrize("off_chord", ["kept", "scaled"])
def test_closed_form_map_is_the_eq22_solution(off_chord: str, rng) -> None:
    """fit_affine's chord-frame closed form equals eq. 22 solved for a, b, c and eq. 21's c'."""
    for _ in range(20):
        points = np.cumsum(rng.normal(size=(300, 2)), axis=0) + rng.normal(0, 100, 2)
        start, goal = rng.normal(0, 50, size=(2, 2))
        fitted = fit_affine(points, start, goal, off_chord)
        a, b, c = points[0], points[-1], points[fitted.third_point]
        frames = []
        for first, last in ((a, b), (start, goal)):
            chord = last - first
            along = chord / np.linalg.norm(chord)
            frames.append(((first + last) / 2, along, np.array([-along[1], along[0]])))
        (middle, along, side), (new_middle, new_along, new_side) = frames
        k = np.linalg.norm(goal - start) / np.linalg.norm(b - a) if off_chord == "scaled" else 1.0
        image = (
            new_middle
            + k * ((c - middle) @ along) * new_along
            + k * ((c - middle) @ side) * new_side
        )
        matrix = solve_eq22(np.stack([a, b, c]), np.stack([start, goal, image]))
        np.testing.assert_allclose(fitted.linear, matrix[:, :2], rtol=1e-9, atol=1e-12)
        expected = points @ matrix[:, :2].T + matrix[:, 2]
        np.testing.assert_allclose(fitted.apply(points), expected, rtol=1e-9, atol=1e-8)


def test_fit_affine_defaults_to_the_generalisers_default(sshape: Demonstration) -> None:
    """One source for the paper's main choice: the function and the plugin agree."""
    start, goal = np.array([0.0, 0.0]), np.array([300.0, 20.0])
    points = sshape.positions
    by_default = fit_affine(points, start, goal).apply(points)
    plugin = AffineGeneraliser().generalise(sshape, Task(start, goal)).positions
    np.testing.assert_allclose(by_default, plugin, atol=1e-9)
    kept = fit_affine(points, start, goal, "kept").apply(points)
    assert np.abs(kept - by_default).max() > 1.0  # the two choices differ on a longer chord

"""Property-based reliability tests of the filters, representations, generalisers and metrics.

Hypothesis draws trajectories of every length from each plugin's documented minimum up to 300
points, in 2D and 3D, at scales from 1e-6 to 1e6 and offsets up to 1e6, with near-degenerate
geometry: almost straight lines, almost closed curves, repeated points and plateaus, constant
trajectories, spikes, and irregular time stamps. Every call must either return finite output
that keeps the plugin's documented invariants, or raise an :class:`~lfdkit.errors.LfdError`
with a one-line message naming what was wrong. Any other exception, any numpy warning and any
floating-point overflow, division by zero or invalid operation fails the test.

Tolerances are relative to the size of the data plus a few units in the last place of its
largest coordinate: a curve of size 1e-6 at 1e6 from the origin is only stored to about four
digits, and no algorithm can do better than its input.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lfdkit.errors import ConfigError, DataError, LfdError
from lfdkit.filters.mad import MadFilter, mad_bounds
from lfdkit.filters.noise import NoiseFilter
from lfdkit.filters.normalize import NormalizeFilter
from lfdkit.filters.quat_outliers import QuatOutliersFilter
from lfdkit.filters.resample import ResampleFilter
from lfdkit.filters.svd_plane import SvdPlaneFilter
from lfdkit.generalisers.affine import AffineGeneraliser, fit_affine, plane_normal
from lfdkit.metrics.trajectory import resample_to
from lfdkit.registry import GENERALISERS, METRICS, REPRESENTATIONS
from lfdkit.task import Task
from lfdkit.types import Demonstration, DemoSet

pytestmark = pytest.mark.filterwarnings("error")

#: Relative size under which lengths count as zero for the affine generaliser (its _TOLERANCE).
AFFINE_TOLERANCE = 1e-9
ULP_FACTOR = 64  # rounding allowance, in units in the last place of the largest coordinate


def checked(max_examples: int) -> settings:
    """Repeatable settings: fixed derandomised examples, no deadline, no example database."""
    return settings(
        max_examples=max_examples,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


@pytest.fixture(autouse=True, scope="module")
def _floating_point_errors_raise():
    """Overflow, division by zero and invalid operations raise instead of warning."""
    with np.errstate(over="raise", divide="raise", invalid="raise", under="ignore"):
        yield


# -- what a call may do: finite output or a clear LfdError ---------------------------------


def assert_clear(error: LfdError, *names: str) -> None:
    """A one-line, non-empty message that names one of ``names`` (plugin or input)."""
    message = str(error)
    assert message.strip() and "\n" not in message, repr(message)
    assert any(name in message for name in names), f"{message!r} names none of {names}"


def outcome(call, *names: str):
    """``call()``'s result, or ``None`` if it raised an LfdError with a clear message."""
    try:
        return call()
    except LfdError as error:
        assert_clear(error, *names)
        return None


def tolerance(*arrays: np.ndarray, rel: float = 1e-9) -> float:
    """``rel`` times the arrays' extent plus rounding at their largest coordinate."""
    extent = max(float(np.ptp(a, axis=0).max()) for a in arrays)
    magnitude = max(float(np.abs(a).max()) for a in arrays)
    return rel * extent + ULP_FACTOR * float(np.spacing(magnitude))


def extent_of(positions: np.ndarray) -> float:
    return float(np.ptp(positions, axis=0).max())


# -- strategies ----------------------------------------------------------------------------

KINDS = ("smooth", "straight", "closed", "plateau", "constant", "spiky")
DETAILS = (0.0, 1e-12, 1e-9, 1e-6, 1e-3, 0.1)  # wiggle of 'straight', gap of 'closed'...


@dataclass(frozen=True)
class Case:
    """A drawn trajectory and how it was made (for tolerances and expected refusals)."""

    positions: np.ndarray  # (n_points, n_dims)
    times: np.ndarray  # (n_points,) seconds
    kind: str
    detail: float
    scale: float

    @property
    def n_points(self) -> int:
        return len(self.positions)

    @property
    def demo(self) -> Demonstration:
        return Demonstration(self.positions, self.times, label="x", source=f"{self.kind} case")

    def demoset(self, *others: Case) -> DemoSet:
        return DemoSet((self.demo, *(o.demo for o in others)))


def _rotation(rng: np.random.Generator, n_dims: int) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(n_dims, n_dims)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def _smooth(tau: np.ndarray, n_dims: int, rng: np.random.Generator) -> np.ndarray:
    start, goal = rng.uniform(-1.0, 1.0, (2, n_dims))
    freq = rng.uniform(0.3, 3.0, (3, 1, n_dims))
    amp = rng.uniform(-0.5, 0.5, (3, 1, n_dims))
    phase = rng.uniform(0.0, 2 * np.pi, (3, 1, n_dims))
    wave = amp * (np.sin(2 * np.pi * freq * tau[None, :, None] + phase) - np.sin(phase))
    return start + (goal - start) * tau[:, None] + wave.sum(axis=0)


def unit_shape(
    kind: str, detail: float, tau: np.ndarray, n_dims: int, rng: np.random.Generator
) -> np.ndarray:
    """``(len(tau), n_dims)`` positions of size about 1 at normalised times ``tau``."""
    n = len(tau)
    if kind == "smooth":
        return _smooth(tau, n_dims, rng)
    if kind == "straight":  # uniform speed along a line, off it by `detail`
        start, goal = rng.uniform(-1.0, 1.0, (2, n_dims))
        return start + (goal - start + 0.1) * tau[:, None] + detail * rng.normal(size=(n, n_dims))
    if kind == "closed":  # an ellipse, open by an angle of 2 pi `detail`
        angle = 2 * np.pi * (1.0 - detail) * tau
        flat = np.column_stack([np.cos(angle), rng.uniform(0.2, 1.0) * np.sin(angle)])
        if detail == 0.0:
            flat[-1] = flat[0]
        if n_dims == 1:
            return flat[:, :1]
        return np.pad(flat, ((0, 0), (0, n_dims - 2))) @ _rotation(rng, n_dims).T
    if kind == "plateau":  # rests at the start, somewhere inside and at the goal
        moving = _smooth(tau, n_dims, rng)
        index = np.sort(rng.integers(0, n, n))
        index[: int(rng.uniform(0.0, 0.6) * n)] = 0
        index[n - int(rng.uniform(0.0, 0.3) * n) :] = n - 1
        index[0], index[-1] = 0, n - 1
        return moving[np.maximum.accumulate(index)]
    if kind == "constant":
        return np.repeat(rng.uniform(-1.0, 1.0, (1, n_dims)), n, axis=0)
    spiky = _smooth(tau, n_dims, rng) + detail * rng.normal(size=(n, n_dims))
    spikes = rng.integers(0, n, max(1, n // 50))
    spiky[spikes] += rng.choice([-5.0, 5.0], (len(spikes), n_dims))
    return spiky


def _times(timing: str, n: int, duration: float, rng: np.random.Generator) -> np.ndarray:
    if timing == "uniform":
        return np.linspace(0.0, duration, n)
    steps = rng.exponential(1.0, n - 1) + 1e-3
    if timing == "gappy":  # a few long pauses in the recording
        steps[rng.integers(0, n - 1, max(1, n // 20))] *= 50.0
    return np.concatenate([[0.0], np.cumsum(steps)]) * duration / steps.sum()


scales = st.one_of(st.sampled_from([1e-6, 1.0, 1e6]), st.floats(-6.0, 6.0).map(lambda e: 10**e))
offset_sizes = st.one_of(st.sampled_from([0.0, 1e6]), st.floats(0.0, 6.0).map(lambda e: 10**e))


@st.composite
def cases(
    draw,
    min_points: int = 2,
    max_points: int = 300,
    dims: tuple[int, ...] = (2, 3),
    kinds: tuple[str, ...] = KINDS,
    planar: bool = False,
    timings: tuple[str, ...] = ("uniform",),
    max_ratio: float = math.inf,
    details: tuple[float, ...] = DETAILS,
) -> Case:
    """A trajectory; ``planar`` 3D ones lie in a random plane; ``max_ratio`` caps offset/scale."""
    n = draw(st.integers(min_points, max_points))
    n_dims = draw(st.sampled_from(dims))
    kind = draw(st.sampled_from(kinds))
    detail = draw(st.sampled_from(details))
    timing = draw(st.sampled_from(timings))
    scale = draw(scales)
    offset_size = min(draw(offset_sizes), max_ratio * scale)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    times = _times(timing, n, draw(st.sampled_from([1e-3, 1.0, 1e3])), rng)
    tau = (times - times[0]) / (times[-1] - times[0]) if n > 1 else np.zeros(1)
    if planar:
        flat = unit_shape(kind, detail, tau, 2, rng)
        shape = np.pad(flat, ((0, 0), (0, n_dims - 2))) @ _rotation(rng, n_dims).T
    else:
        shape = unit_shape(kind, detail, tau, n_dims, rng)
    direction = rng.normal(size=n_dims)
    offset = offset_size * direction / np.linalg.norm(direction)
    return Case(shape * scale + offset, times, kind, detail, scale)


@st.composite
def same_dims(draw, n_cases: int, **kwargs) -> list[Case]:
    """``n_cases`` trajectories with one dimensionality."""
    n_dims = draw(st.sampled_from(kwargs.pop("dims", (2, 3))))
    return [draw(cases(dims=(n_dims,), **kwargs)) for _ in range(n_cases)]


@st.composite
def targets(draw, case: Case) -> tuple[np.ndarray, np.ndarray]:
    """A new start and goal: a similar chord, random points, equal or almost equal points."""
    n_dims = case.positions.shape[1]
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    how = draw(st.sampled_from(["similar", "random", "equal", "almost_equal"]))
    size = draw(scales)
    centre = draw(offset_sizes) * rng.normal(size=n_dims) / math.sqrt(n_dims)
    if how == "similar":
        ends = np.stack([case.positions[0], case.positions[-1]])
        ends = ends @ _rotation(rng, n_dims).T * draw(st.floats(1e-3, 1e3)) + centre
        return ends[0], ends[1]
    start = centre + size * rng.uniform(-1.0, 1.0, n_dims)
    if how == "random":
        return start, centre + size * rng.uniform(-1.0, 1.0, n_dims)
    if how == "equal":
        return start, start.copy()
    return start, start + draw(st.sampled_from([1e-12, 1e-9, 1e-6])) * size


# -- filters -------------------------------------------------------------------------------


@checked(200)
@given(
    case=cases(min_points=2, timings=("uniform", "irregular")),
    b=st.sampled_from([0.5, 1.0, 3.0]),
    window=st.sampled_from([None, None, 3, 5, 11, 21]),
)
def test_mad_never_moves_points_inside_its_bounds(case: Case, b: float, window) -> None:
    mad = MadFilter(b=b, window=window)
    out = outcome(lambda: mad.fit_transform(case.demoset()), "mad")
    if out is None:  # the one documented refusal: fewer points than the window
        assert window is not None and case.n_points < window
        return
    positions, clipped = case.positions, out[0].positions
    low, high = mad_bounds(positions, mad.a, b, window)
    inside = (positions >= low) & (positions <= high)
    np.testing.assert_array_equal(clipped[inside], positions[inside])
    np.testing.assert_array_equal(clipped[~inside], np.where(positions < low, low, high)[~inside])
    np.testing.assert_array_equal(out[0].times, case.times)
    np.testing.assert_array_equal(mad.forward(positions), clipped)
    report = mad.report()
    assert report["n_clipped"] == int((~inside).any(axis=1).sum())
    assert 0.0 <= report["fraction_clipped"] <= 1.0


@checked(120)
@given(case=cases(min_points=2, dims=(3,), planar=True), split=st.floats(0.0, 1.0))
def test_svd_plane_lifts_planar_points_back_exactly(case: Case, split: float) -> None:
    # Two demonstrations in the same plane: the trajectory cut in two (each at least 2 points).
    cut = min(max(2, int(split * case.n_points)), case.n_points - 2)
    pieces = [case.positions[: cut + 2], case.positions[cut:]] if case.n_points >= 4 else []
    demos = DemoSet(tuple(Demonstration.from_positions(p) for p in pieces) or (case.demo,))
    plane = outcome(lambda: SvdPlaneFilter().fit(demos), "svd_plane")
    if plane is None:  # fewer than 3 points in all
        assert case.n_points < 3
        return
    tol = tolerance(case.positions)
    flat = plane.forward(case.positions)
    assert flat.shape == (case.n_points, 2) and np.all(np.isfinite(flat))
    np.testing.assert_allclose(plane.inverse(flat), case.positions, rtol=0, atol=tol)
    assert plane.residual_rms <= tol and plane.residual_max <= tol
    np.testing.assert_allclose(plane.basis.T @ plane.basis, np.eye(2), atol=1e-12)
    np.testing.assert_allclose(np.cross(*plane.basis.T), plane.normal, atol=1e-12)
    np.testing.assert_allclose(plane.forward(plane.inverse(flat)), flat, atol=tol)
    transformed = plane.transform(demos)
    assert transformed.n_dims == 2 and len(transformed) == len(demos)


@checked(80)
@given(case=cases(min_points=3, dims=(2, 3, 4)), wrong=st.sampled_from([1, 3, 4]))
def test_svd_plane_projects_any_input_or_names_the_dimension(case: Case, wrong: int) -> None:
    plane = outcome(lambda: SvdPlaneFilter().fit(case.demoset()), "svd_plane")
    if plane is None:
        assert case.positions.shape[1] != 3
        return
    lifted = plane.inverse(plane.forward(case.positions))
    offset = case.positions - lifted  # dropped part: along the normal only
    tol = tolerance(case.positions)
    np.testing.assert_allclose(offset @ plane.basis, 0.0, atol=tol)
    assert np.abs(offset @ plane.normal).max() <= plane.residual_max + tol
    assert outcome(lambda: plane.inverse(np.zeros((5, wrong))), "svd_plane") is None


@checked(150)
@given(
    case=cases(min_points=2, timings=("uniform", "irregular", "gappy")),
    n_points=st.integers(2, 300),
    by=st.sampled_from(["time", "arc_length"]),
)
def test_resample_keeps_endpoints_and_the_length_asked(case: Case, n_points: int, by) -> None:
    out = ResampleFilter(n_points, by).transform(case.demoset())[0]
    assert out.positions.shape == (n_points, case.positions.shape[1])
    np.testing.assert_array_equal(out.positions[0], case.positions[0])
    np.testing.assert_array_equal(out.positions[-1], case.positions[-1])
    assert out.times[0] == case.times[0] and out.times[-1] <= case.times[-1]
    if by == "time":
        assert out.times[-1] == case.times[-1]
    # Linear interpolation never leaves the bounding box of the input.
    assert np.all(out.positions >= case.positions.min(0)) and np.all(
        out.positions <= case.positions.max(0)
    )


@checked(120)
@given(
    demos=st.integers(1, 3).flatmap(lambda k: same_dims(k, dims=(1, 2, 3))),
    mode=st.sampled_from(["minmax", "zscore"]),
)
def test_normalize_inverse_undoes_transform(demos: list[Case], mode: str) -> None:
    demo_set = demos[0].demoset(*demos[1:])
    norm = NormalizeFilter(mode).fit(demo_set)
    restored = NormalizeFilter(mode)
    restored.load_state(norm.state())
    points = np.concatenate([c.positions for c in demos])
    for case in demos:
        forward = norm.forward(case.positions)
        assert np.all(np.isfinite(forward))
        np.testing.assert_array_equal(restored.forward(case.positions), forward)
        np.testing.assert_allclose(
            norm.inverse(forward), case.positions, rtol=0, atol=tolerance(points, rel=0.0)
        )
    scaled = norm.forward(points)
    spread = np.ptp(points, axis=0)
    moving = spread > 1e-6 * np.abs(points).max(axis=0)  # well above rounding
    if mode == "minmax" and moving.any():  # the largest half-range becomes 1, to rounding
        resolution = ULP_FACTOR * float(np.spacing(np.abs(points).max())) / spread.max()
        assert abs(np.abs(scaled).max() - 1.0) <= 1e-9 + resolution
    if mode == "zscore":
        np.testing.assert_allclose(scaled[:, moving].mean(axis=0), 0.0, atol=1e-6)
        np.testing.assert_allclose(scaled[:, moving].std(axis=0), 1.0, rtol=1e-6)


@checked(60)
@given(
    case=cases(min_points=2, max_points=100),
    sigma=st.one_of(
        st.sampled_from([0.0, -1.0, math.nan, math.inf]), st.floats(0.0, 1e6, allow_nan=False)
    ),
    seed=st.integers(0, 2**31),
)
def test_noise_is_finite_seeded_and_only_moves_positions(case: Case, sigma: float, seed) -> None:
    noise = outcome(lambda: NoiseFilter(sigma=sigma, seed=seed), "noise")
    if noise is None:
        assert not (math.isfinite(sigma) and sigma >= 0)
        return
    first, second = noise.transform(case.demoset()), noise.transform(case.demoset())
    np.testing.assert_array_equal(first[0].positions, second[0].positions)  # same seed
    np.testing.assert_array_equal(first[0].times, case.times)
    assert np.all(np.isfinite(first[0].positions))
    if sigma == 0.0:
        np.testing.assert_array_equal(first[0].positions, case.positions)
    np.testing.assert_array_equal(noise.inverse(case.positions), case.positions)


# -- representations -----------------------------------------------------------------------

bezier_params = st.fixed_dictionaries(
    {
        "method": st.sampled_from(["quadratic", "bernstein"]),
        "n_segments": st.integers(1, 30),
        "continuity": st.sampled_from([0, 1]),
        "degree": st.integers(1, 20),
        "n_points": st.one_of(st.none(), st.integers(2, 300)),
        "n_augment": st.integers(0, 3),
        "mix": st.booleans(),
    }
)


@checked(250)
@given(
    demos=st.integers(1, 2).flatmap(
        lambda k: same_dims(k, min_points=2, timings=("uniform", "irregular", "gappy", "gappy"))
    ),
    params=bezier_params,
    seed=st.integers(0, 2**31),
)
def test_bezier_fits_any_curve_finitely(demos: list[Case], params, seed) -> None:
    bezier = REPRESENTATIONS.build("bezier", params)
    demo_set = demos[0].demoset(*demos[1:])
    fitted = outcome(lambda: bezier.fit(demo_set), "bezier")
    if fitted is None:
        return
    out = bezier.reconstruct()
    for case, curve in zip(demos, out, strict=True):
        n = params["n_points"] or case.n_points
        assert curve.positions.shape == (n, case.positions.shape[1])
        assert np.all(np.isfinite(curve.positions))
        assert curve.times[0] == case.times[0] and curve.times[-1] == case.times[-1]
    for rmse in bezier.fit_rmse:
        assert math.isfinite(rmse) and rmse >= 0
    training = bezier.training_set(np.random.default_rng(seed))
    assert len(training) == len(demos) * (1 + params["n_augment"])
    for demo in training:
        assert np.all(np.isfinite(demo.positions))


@checked(200)
@given(
    case=cases(
        min_points=2,
        kinds=("straight", "constant"),
        details=(0.0,),
        timings=("uniform", "irregular", "gappy"),
    ),
    params=bezier_params,
)
def test_bezier_reproduces_a_line_between_its_samples(case: Case, params) -> None:
    """A line at uniform speed is a Bézier curve of every degree: its fit is the line itself,
    also where the samples leave gaps, or the fit is refused as under-determined."""
    bezier = REPRESENTATIONS.build("bezier", params)
    if outcome(lambda: bezier.fit(case.demoset()), "bezier") is None:
        return
    curve = bezier.reconstruct()[0]
    tau = (curve.times - case.times[0]) / (case.times[-1] - case.times[0])
    line = case.positions[0] + (case.positions[-1] - case.positions[0]) * tau[:, None]
    # The samples are a line only to their rounding, which the fit amplifies in gaps.
    tol = tolerance(case.positions, rel=1e-7) * (1.0 + bezier_amplification(params, case))
    np.testing.assert_allclose(curve.positions, line, rtol=0, atol=tol)


def bezier_amplification(params: dict, case: Case) -> float:
    """Largest factor by which the fit can scale a perturbation of the samples (Lebesgue
    constant): fitting the identity as an ``n``-dimensional trajectory gives the whole linear
    map from samples to the reconstructed curve."""
    identity = Demonstration(np.eye(case.n_points), case.times)
    operator = REPRESENTATIONS.build("bezier", {**params, "n_points": None})
    operator = operator.fit(DemoSet((identity,))).reconstruct()[0].positions
    return float(np.abs(operator).sum(axis=1).max())


@checked(250)
@given(
    case=cases(min_points=2, timings=("uniform", "gappy", "gappy")),
    params=bezier_params,
    shift=offset_sizes,
)
def test_bezier_fit_moves_with_the_data(case: Case, params, shift: float) -> None:
    """Bézier bases sum to one, so the fit of a translated curve is the translated fit."""
    moved = case.positions + shift
    positions = moved - shift  # exactly what survives the move's rounding
    bezier = REPRESENTATIONS.build("bezier", {**params, "n_points": None})
    base = DemoSet((Demonstration(positions, case.times),))
    if outcome(lambda: bezier.fit(base), "bezier") is None:  # under-determined: refused
        return
    fitted = bezier.reconstruct()[0].positions
    bezier.fit(DemoSet((Demonstration(moved, case.times),)))
    amplification = bezier_amplification(params, case)
    tol = tolerance(positions, moved, rel=1e-9) * (1.0 + amplification)
    np.testing.assert_allclose(bezier.reconstruct()[0].positions - shift, fitted, atol=tol)


@checked(50)
@given(case=cases(min_points=2), n_points=st.one_of(st.none(), st.integers(2, 300)))
def test_raw_representation_keeps_or_resamples(case: Case, n_points) -> None:
    raw = REPRESENTATIONS.build("raw").fit(case.demoset())
    out = raw.reconstruct(n_points)[0]
    assert out.n_points == (n_points or case.n_points)
    np.testing.assert_array_equal(out.positions[[0, -1]], case.positions[[0, -1]])
    assert len(raw.training_set(np.random.default_rng(0))) == 1


# -- generalisers --------------------------------------------------------------------------


def _affine_refusal_expected(positions: np.ndarray, start, goal) -> bool:
    """Documented refusals: a closed curve to distinct points, an open one to a single point."""
    extent = max(float(np.abs(positions - positions[0]).max()), 1e-300)
    closed = np.linalg.norm(positions[-1] - positions[0]) <= AFFINE_TOLERANCE * extent
    new_closed = np.linalg.norm(goal - start) <= AFFINE_TOLERANCE * extent
    return bool(closed != new_closed)


def _end_tolerance(
    generaliser: AffineGeneraliser, source: np.ndarray, generalised: np.ndarray, start, goal
) -> float:
    """Relative to the result's size, plus rounding at its magnitude and inside the maps."""
    size = max(float(np.linalg.norm(goal - start)), extent_of(generalised))
    magnitude = float(np.abs(generalised).max())
    # A map sums terms of size |linear| |p - anchor|: a strong shear rounds at that size.
    reach = float(np.abs(source - source[0]).max())
    terms = max(float(np.linalg.norm(m.linear, 2)) for m in generaliser.maps) * reach
    return 1e-9 * size + ULP_FACTOR * float(np.spacing(max(magnitude, terms)))


@checked(500)
@given(
    data=st.data(),
    case=cases(min_points=2, dims=(2, 3)),
    planar=st.booleans(),
    off_chord=st.sampled_from(["kept", "scaled"]),
)
def test_affine_maps_start_and_goal_exactly(data, case: Case, planar: bool, off_chord) -> None:
    if planar and case.positions.shape[1] == 3:
        case = data.draw(cases(min_points=2, dims=(3,), planar=True))
    start, goal = data.draw(targets(case))
    generaliser = AffineGeneraliser(off_chord)
    result = outcome(
        lambda: generaliser.generalise(case.demo, Task(start, goal)), "affine", "closed curve"
    )
    if result is None:
        assert _affine_refusal_expected(case.positions, start, goal)
        return
    positions = result.positions
    assert positions.shape == case.positions.shape and np.all(np.isfinite(positions))
    np.testing.assert_array_equal(result.times, case.times)
    tol = _end_tolerance(generaliser, case.positions, positions, start, goal)
    assert np.abs(positions[0] - start).max() <= tol
    report = generaliser.report()
    if report["third_point_index"] == -2:  # both chords below the tolerance: translated
        np.testing.assert_allclose(positions, case.positions - case.positions[0] + start, atol=tol)
        return
    assert np.abs(positions[-1] - goal).max() <= tol
    assert report["min_det"] > 0  # no reflection
    normal = plane_normal(case.positions) if case.positions.shape[1] == 3 else None
    fitted = fit_affine(case.positions, start, goal, off_chord, normal)
    if off_chord == "scaled":  # a similarity: linear.T @ linear is a multiple of the identity
        gram = fitted.linear.T @ fitted.linear
        size = np.trace(gram) / len(gram)
        np.testing.assert_allclose(gram, size * np.eye(len(gram)), rtol=0, atol=1e-6 * size)


@checked(300)
@given(
    data=st.data(),
    case=cases(min_points=2, dims=(2, 3), max_points=200),
    n_via=st.integers(1, 3),
    off_chord=st.sampled_from(["kept", "scaled"]),
)
def test_affine_passes_through_via_points(data, case: Case, n_via: int, off_chord) -> None:
    start, goal = data.draw(targets(case))
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    spread = data.draw(st.sampled_from([0.0, 0.1, 1.0])) * max(
        extent_of(case.positions), float(np.linalg.norm(goal - start))
    )
    base = start + (case.positions - case.positions[0])  # roughly where the result will lie
    picks = np.sort(rng.integers(0, case.n_points, n_via))
    via = [base[i] + spread * rng.normal(size=len(start)) for i in picks]
    generaliser = AffineGeneraliser(off_chord)
    result = outcome(
        lambda: generaliser.generalise(case.demo, Task(start, goal, via)),
        "affine",
        "via-points",
        "closed curve",
    )
    if result is None:
        return
    positions = result.positions
    assert np.all(np.isfinite(positions))
    tol = _end_tolerance(generaliser, case.positions, positions, start, goal)
    assert np.abs(positions[0] - start).max() <= tol
    assert np.abs(positions[-1] - goal).max() <= tol
    for point in via:
        assert np.linalg.norm(positions - point, axis=1).min() <= tol * math.sqrt(len(start))


@checked(30)
@given(
    data=st.data(),
    case=cases(min_points=2, max_points=60, dims=(2, 3)),
    with_via=st.booleans(),
)
def test_dmp_generaliser_starts_at_start_and_stays_bounded(data, case: Case, with_via) -> None:
    start, goal = data.draw(targets(case))
    via = [case.positions[len(case.positions) // 2]] if with_via else []
    generaliser = GENERALISERS.build("dmp")
    result = outcome(lambda: generaliser.generalise(case.demo, Task(start, goal, via)), "dmp")
    if result is None:
        assert with_via
        return
    positions = result.positions
    assert positions.shape == case.positions.shape and np.all(np.isfinite(positions))
    np.testing.assert_array_equal(positions[0], start)
    # Open loop, so the goal is approached, not hit (a short, spiky trajectory ends well short of
    # it); but the rollout never runs away, however few points the trajectory has.
    size = extent_of(case.positions) + float(np.linalg.norm(goal - start))
    tol = tolerance(positions, case.positions, rel=0.0)
    assert np.linalg.norm(positions - start, axis=1).max() <= 10.0 * size + tol
    assert np.linalg.norm(positions[-1] - goal) <= size + tol


@checked(60)
@given(
    data=st.data(),
    demos=st.integers(1, 3).flatmap(lambda k: same_dims(k, min_points=2, max_points=100)),
    n_via=st.integers(0, 2),
)
def test_promp_generaliser_conditions_on_start_goal_and_via_points(data, demos, n_via) -> None:
    case = demos[0]
    start, goal = data.draw(targets(case))
    picks = sorted(data.draw(st.lists(st.integers(1, case.n_points - 1), min_size=n_via)))
    via = [start + case.positions[i] - case.positions[0] for i in picks[:n_via]]
    generaliser = GENERALISERS.build("promp")
    demo_set = case.demoset(*demos[1:])
    result = outcome(
        lambda: generaliser.generalise(case.demo, Task(start, goal, via), demos=demo_set),
        "promp",
        "via-points",
    )
    if result is None:
        return
    positions = result.positions
    assert positions.shape == case.positions.shape and np.all(np.isfinite(positions))
    # Conditioning moves the weights by as much as the targets, the demonstrations' spread and
    # the trajectory differ: exact to rounding at that size.
    points = [positions, *(c.positions for c in demos), np.stack([start, goal, *via])]
    everything = np.concatenate(points)
    tol = 1e-6 * extent_of(everything) + tolerance(everything, rel=0.0)
    assert np.abs(positions[0] - start).max() <= tol
    assert np.abs(positions[-1] - goal).max() <= tol
    for point in via:
        assert np.linalg.norm(positions - point, axis=1).min() <= tol * math.sqrt(len(start))


@checked(10)
@given(case=cases(min_points=2, max_points=50))
def test_none_generaliser_returns_the_trajectory(case: Case) -> None:
    generaliser = GENERALISERS.build("none")
    assert not generaliser.active
    out = generaliser.generalise(case.demo, Task(case.positions[0], case.positions[-1]))
    np.testing.assert_array_equal(out.positions, case.positions)


# -- metrics -------------------------------------------------------------------------------

DISTANCES = ("rmse", "dtw", "frechet", "start_error", "goal_error")  # scale like the positions
SQUARED = ("mse", "jerk")  # scale like the positions squared
SHAPE = ("dca", "procrustes")  # invariant under similarity maps
METRIC_NAMES = (*DISTANCES, *SQUARED, *SHAPE)


def metric(name: str):
    return METRICS.build(name)


@checked(150)
@given(case=cases(min_points=2))
def test_metrics_of_identical_trajectories(case: Case) -> None:
    x = case.positions
    constant = bool(np.all(x == x[0]))
    for name in METRIC_NAMES:
        value = metric(name)(x, x.copy())
        assert math.isfinite(value) and value >= 0.0, (name, value)
        if name == "dca":
            assert value == pytest.approx(0.0 if constant else 1.0, abs=1e-6), value
        elif name == "procrustes":  # dimensionless: rounding relative to the curve's radius
            radius = float(np.sqrt(np.mean(np.sum((x - x.mean(0)) ** 2, axis=1))))
            allowed = 1e-6 + ULP_FACTOR * float(np.spacing(np.abs(x).max())) / max(radius, 1e-300)
            assert value <= allowed, (name, value)
        elif name != "jerk":
            assert value <= tolerance(x) ** (2 if name == "mse" else 1), (name, value)


def _rounding(*arrays: np.ndarray) -> float:
    """A few units in the last place of the largest coordinate of ``arrays``."""
    return 16.0 * max(float(np.spacing(np.abs(a).max())) for a in arrays)


def _radius(positions: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((positions - positions.mean(0)) ** 2, axis=1))))


@checked(150)
@given(
    pair=same_dims(2, min_points=2, max_points=150),
    factor=st.floats(-3.0, 3.0).map(lambda e: 10**e),
    shift=st.floats(-3.0, 3.0).map(lambda e: 10**e),
    seed=st.integers(0, 2**32 - 1),
)
def test_metrics_scale_translate_and_rotate_as_documented(pair, factor, shift, seed) -> None:
    x, y = pair[0].positions, pair[1].positions
    rng = np.random.default_rng(seed)
    n_dims = x.shape[1]
    rotation = _rotation(rng, n_dims)
    offset = shift * max(pair[0].scale, pair[1].scale) * rng.normal(size=n_dims)

    def moved(p: np.ndarray) -> np.ndarray:  # one similarity for both trajectories
        return factor * p @ rotation.T + offset

    mx, my = moved(x), moved(y)
    # Rounding of the coordinates before and after the move, in moved units...
    delta = math.sqrt(n_dims) * max(_rounding(mx, my), factor * _rounding(x, y))
    # ... and relative to each curve's own size, for the dimensionless metrics (which first
    # resample the candidate to the reference's length).
    relative = sum(
        delta / max(factor * _radius(p), 1e-300) + _rounding(p) / max(_radius(p), 1e-300)
        for p in (resample_to(x, len(y)), y)
    )
    allowed = {
        "rmse": delta,
        "frechet": delta,
        "start_error": delta,
        "goal_error": delta,
        "dtw": delta * math.sqrt(len(x) + len(y)),
        "mse": delta,  # on the square root
        "jerk": delta * 8.0 * max(len(x) - 1, 1) ** 3,  # on the square root: 3rd differences
        "dca": 1e3 * relative,
        # Kabsch's cross-covariance squares the shape's conditioning: the rotation about a
        # nearly straight curve's axis is known to sqrt(eps), and so is the residual.
        "procrustes": 1e3 * relative + 2e-8,
    }
    same_length = len(x) == len(y)
    for name in METRIC_NAMES:
        m = metric(name)
        value, after = m(x, y), m(mx, my)
        assert math.isfinite(value) and value >= 0.0 and math.isfinite(after), (name, value)
        if name in SQUARED:  # scale with factor^2: compare square roots
            value, after, expected = math.sqrt(value), math.sqrt(after), factor * math.sqrt(value)
        elif name in SHAPE:
            expected = value
        else:
            expected = factor * value
        assert after == pytest.approx(expected, rel=1e-6, abs=allowed[name]), name
        if name in ("dtw", "frechet", "start_error", "goal_error") or (
            same_length and name in ("mse", "rmse", "dca")
        ):
            assert m(y, x) == pytest.approx(m(x, y), rel=1e-9, abs=1e-300), name
    for name in SHAPE:  # a similarity of the candidate alone changes nothing either
        assert metric(name)(mx, y) == pytest.approx(
            metric(name)(x, y), rel=1e-6, abs=allowed[name] + 1e-9
        ), name


def bad_arrays():
    """Arrays a metric cannot score: wrong rank, no points, NaN or inf."""
    return st.sampled_from(
        [
            np.zeros((0, 2)),
            np.zeros(5),
            np.zeros((2, 3, 2)),
            np.array([[0.0, 0.0], [math.nan, 1.0]]),
            np.array([[0.0, 0.0], [1.0, math.inf]]),
        ]
    )


@checked(60)
@given(
    case=cases(min_points=2, max_points=50, dims=(2,)),
    bad=bad_arrays(),
    other_dims=st.sampled_from([1, 3]),
    name=st.sampled_from(METRIC_NAMES),
    bad_side=st.sampled_from(["candidate", "reference", "dims"]),
)
def test_metrics_name_unusable_input(case: Case, bad, other_dims, name, bad_side) -> None:
    x = case.positions
    if bad_side == "dims":
        if name == "jerk":  # looks at the candidate only
            return
        pair = (x, np.zeros((len(x), other_dims)))
    else:
        pair = (bad, x) if bad_side == "candidate" else (x, bad)
        if name == "jerk" and bad_side == "reference":
            return
    with pytest.raises(DataError) as error:
        metric(name)(*pair)
    assert_clear(error.value, name)


# -- the data types ------------------------------------------------------------------------


@checked(100)
@given(
    case=cases(min_points=1, max_points=40, dims=(1, 2, 3)),
    corrupt=st.sampled_from(["none", "nan", "inf", "repeated_time", "reversed_time", "length"]),
    where=st.floats(0.0, 1.0),
)
def test_demonstration_accepts_finite_data_and_names_bad_data(case: Case, corrupt, where) -> None:
    positions, times = case.positions.copy(), case.times.copy()
    i = min(int(where * case.n_points), case.n_points - 1)
    if corrupt in ("nan", "inf"):
        positions[i, 0] = math.nan if corrupt == "nan" else -math.inf
    elif corrupt == "repeated_time" and case.n_points > 1:
        times[max(i, 1)] = times[max(i, 1) - 1]
    elif corrupt == "reversed_time":
        times = times[::-1]
    elif corrupt == "length":
        times = times[:-1]
    demo = outcome(lambda: Demonstration(positions, times, source="case.csv"), "case.csv")
    should_fail = corrupt != "none" or case.n_points < 2
    if corrupt in ("repeated_time", "reversed_time") and case.n_points < 2:
        should_fail = True
    assert (demo is None) == should_fail
    if demo is not None:
        assert demo.positions.dtype == float and demo.n_points == case.n_points


# -- channels ------------------------------------------------------------------------------

CHANNEL_METRICS = ("orientation_error", "gripper_timing")


def _walk_quaternions(n_points: int, step: float, seed: int) -> np.ndarray:
    """``(n_points, 4)`` orientations of a random walk of ``step`` rad per sample, each with a
    random sign."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    turns = Rotation.from_rotvec(rng.normal(0.0, step, size=(n_points, 3)))
    walk = turns[0]
    quats = [walk.as_quat()]
    for turn in turns[1:]:
        walk = turn * walk
        quats.append(walk.as_quat())
    return np.array(quats) * rng.choice([-1.0, 1.0], size=(n_points, 1))


@checked(60)
@given(
    case=cases(min_points=2, max_points=80),
    step=st.sampled_from([0.0, 0.01, 0.3, 2.0]),
    seed=st.integers(0, 2**31),
)
def test_quat_outliers_gives_unit_continuous_orientations(case: Case, step: float, seed) -> None:
    quats = _walk_quaternions(case.n_points, step, seed)
    demo = Demonstration(case.positions, case.times, source="case.csv", orientations=quats)
    step_filter = QuatOutliersFilter()
    out = outcome(lambda: step_filter.fit_transform(DemoSet((demo,))), "quat_outliers")
    if out is None:
        assert case.n_points < step_filter.config.window
        return
    cleaned = out[0].orientations
    np.testing.assert_allclose(np.linalg.norm(cleaned, axis=1), 1.0, atol=1e-12)
    assert np.all(np.einsum("ij,ij->i", cleaned[1:], cleaned[:-1]) >= 0)
    np.testing.assert_array_equal(out[0].positions, demo.positions)
    if step < 0.1:  # a slow turn has no outlier: kept as it is
        np.testing.assert_array_equal(cleaned, demo.orientations)


@checked(60)
@given(
    n_points=st.integers(1, 80),
    seed=st.integers(0, 2**31),
    angle=st.floats(0.0, 179.0),
)
def test_channel_metrics_of_identical_and_turned_channels(n_points: int, seed, angle) -> None:
    from scipy.spatial.transform import Rotation

    quats = _walk_quaternions(n_points, 0.3, seed)
    orientation_error, gripper_timing = (METRICS.build(name) for name in CHANNEL_METRICS)
    assert orientation_error(quats, -quats) == pytest.approx(0.0, abs=1e-9)
    turned = Rotation.from_rotvec([0.0, 0.0, math.radians(angle)]) * Rotation.from_quat(quats)
    assert orientation_error(turned.as_quat(), quats) == pytest.approx(angle, abs=1e-6)
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.01, 1.0, n_points))
    gripper = rng.uniform(0.0, 1.0, n_points)
    shown = np.c_[times, gripper]
    assert gripper_timing(shown, shown.copy()) == 0.0
    other = np.c_[times, rng.uniform(0.0, 1.0, n_points)]
    assert 0.0 <= gripper_timing(other, shown) <= times[-1] - times[0]


#: The properties above, by the plugins they cover: a plugin registered without one fails here.
COVERED = {
    "filter": {"mad", "svd_plane", "resample", "normalize", "noise", "quat_outliers"},
    "representation": {"bezier", "raw"},
    "generaliser": {"none", "affine", "dmp", "promp"},
    "metric": {*METRIC_NAMES, *CHANNEL_METRICS},
}


def test_every_built_in_plugin_has_properties() -> None:
    from lfdkit.registry import ALL

    for kind, names in COVERED.items():
        registry = ALL[kind]
        # Built-ins only: other tests register example and throw-away plugins.
        built_in = {
            name
            for name in registry.names()
            if getattr(registry.get(name), "__module__", "").startswith("lfdkit.")
        }
        assert built_in == names, f"{kind}: give the new plugin a property here"


def test_configuration_errors_name_the_key() -> None:
    """Bad values of the parameters drawn above raise ConfigError (not the properties' job)."""
    for build in (
        lambda: MadFilter(window=4),
        lambda: ResampleFilter(n_points=1),
        lambda: REPRESENTATIONS.build("bezier", {"n_segments": 0}),
        lambda: AffineGeneraliser(off_chord="sideways"),  # type: ignore[arg-type]
    ):
        with pytest.raises(ConfigError) as error:
            build()
        assert_clear(error.value, "mad", "resample", "bezier", "affine")

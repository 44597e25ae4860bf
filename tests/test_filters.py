from __future__ import annotations

import numpy as np
import pytest
import yaml
from conftest import ROOT

from lfdkit.datasets.handwriting import HandwritingDataset
from lfdkit.errors import CheckpointError, ConfigError, DataError, PluginError
from lfdkit.filters.chain import FilterChain
from lfdkit.filters.mad import MadFilter, mad_bounds
from lfdkit.filters.normalize import NormalizeFilter
from lfdkit.filters.resample import ResampleFilter, resample_demo
from lfdkit.filters.svd_plane import SvdPlaneFilter, fit_plane
from lfdkit.types import Demonstration, DemoSet


def one(positions: np.ndarray) -> DemoSet:
    return DemoSet((Demonstration.from_positions(positions),))


def test_planted_outlier_is_clipped_to_the_mad_bound(rng) -> None:
    positions = rng.normal(0.0, 1.0, (200, 3))
    positions[57] = [40.0, -35.0, 0.5]
    low, high = mad_bounds(positions, 1.4826, 3.0)
    mad = MadFilter(a=1.4826, b=3.0)
    out = mad.fit_transform(one(positions))[0].positions
    median = np.median(positions, axis=0)
    spread = np.median(np.abs(positions - median), axis=0)
    assert out[57, 0] == pytest.approx(median[0] + 1.4826 * 3 * spread[0])
    assert out[57, 1] == pytest.approx(median[1] - 1.4826 * 3 * spread[1])
    assert out[57, 2] == positions[57, 2]  # inside its bound: untouched
    inside = np.all((positions > low) & (positions < high), axis=1)
    np.testing.assert_array_equal(out[inside], positions[inside])  # never moves inliers
    assert mad.report()["n_clipped"] == int((~inside).sum())


def test_local_mad_removes_spikes_of_a_3d_recording() -> None:
    noisy = HandwritingDataset(n_demos=3, as_3d=True).load()
    clean = HandwritingDataset(n_demos=3, as_3d=True, sensor_noise_mm=0.0, spike_rate=0.0).load()
    mad = MadFilter(window=11)
    out = mad.fit_transform(noisy)
    before = max(np.abs(n.positions - c.positions).max() for n, c in zip(noisy, clean, strict=True))
    after = max(np.abs(o.positions - c.positions).max() for o, c in zip(out, clean, strict=True))
    assert before > 10.0 and after < 3.0
    assert MadFilter(window=11).fit(clean).report()["n_clipped"] <= 3  # a clean motion is kept
    with pytest.raises(ConfigError, match="odd"):
        MadFilter(window=4)
    with pytest.raises(DataError, match="fewer than the window"):
        MadFilter(window=21).fit_transform(one(np.zeros((10, 3))))


def test_svd_plane_recovers_a_known_normal_and_lifts_back(rng) -> None:
    normal = np.array([0.3, -0.5, 0.8])
    normal /= np.linalg.norm(normal)
    u = np.cross(normal, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    coords = rng.uniform(-50, 50, (500, 2))
    points = np.array([100.0, 20.0, -5.0]) + coords @ np.stack([u, v])
    centre, basis, found, residual = fit_plane(points)
    assert min(np.linalg.norm(found - normal), np.linalg.norm(found + normal)) < 1e-6
    assert residual < 1e-9
    plane = SvdPlaneFilter().fit(one(points))
    flat = plane.forward(points)
    np.testing.assert_allclose(plane.inverse(flat), points, atol=1e-9)  # identity in the plane
    np.testing.assert_allclose(np.cross(basis[:, 0], basis[:, 1]), found, atol=1e-12)
    off = points + 3.0 * normal
    lifted = plane.inverse(plane.forward(off))
    np.testing.assert_allclose(lifted, points, atol=1e-9)  # projection drops the normal part
    with pytest.raises(DataError, match="needs 3D"):
        SvdPlaneFilter().fit(one(coords))


def test_svd_plane_keeps_letters_upright() -> None:
    dataset = HandwritingDataset(n_demos=1, as_3d=True, sensor_noise_mm=0, spike_rate=0)
    flat2d = HandwritingDataset(n_demos=1).load()[0].positions
    demo = dataset.load()
    out = SvdPlaneFilter().fit_transform(demo)[0].positions
    a, b = out - out.mean(0), flat2d - flat2d.mean(0)
    u, _, vt = np.linalg.svd(b.T @ a)
    best = u @ vt  # rotation or reflection best mapping the projection onto the letter
    assert np.linalg.det(best) > 0  # not mirrored
    assert abs(np.degrees(np.arctan2(best[1, 0], best[0, 0]))) < 10.0  # upright
    np.testing.assert_allclose(a @ best.T, b, atol=1e-6)  # and rigid: shape kept exactly


def test_resample_by_time_and_by_arc_length() -> None:
    times = np.array([0.0, 0.1, 0.2, 1.0])
    positions = np.array([[0.0, 0], [1, 0], [2, 0], [3, 0]])
    demo = Demonstration(positions, times)
    by_time = resample_demo(demo, 11, "time")
    np.testing.assert_allclose(by_time.times, np.linspace(0, 1, 11))
    assert by_time.positions[5, 0] == pytest.approx(2.0 + 0.3 / 0.8)
    by_arc = resample_demo(demo, 7, "arc_length")
    np.testing.assert_allclose(by_arc.positions[:, 0], np.linspace(0, 3, 7))
    with pytest.raises(ConfigError):
        ResampleFilter(n_points=1)


def test_normalize_and_chain_are_invertible() -> None:
    demos = HandwritingDataset(n_demos=2, as_3d=True).load()
    chain = FilterChain.from_config(
        {"mad": {"window": 21}, "svd_plane": {}, "resample": {"n_points": 100}, "normalize": {}}
    )
    out = chain.fit_transform(demos)
    assert out.stack().shape == (2, 100, 2)
    assert np.abs(out.stack()).max() == pytest.approx(1.0)
    lifted = chain.inverse(out[0].positions)
    plane = chain.find("svd_plane")
    assert lifted.shape == (100, 3)
    assert np.abs((lifted - plane.centre) @ plane.normal).max() < 1e-9
    normalize = NormalizeFilter(mode="zscore").fit(demos)
    np.testing.assert_allclose(
        normalize.inverse(normalize.forward(demos[0].positions)), demos[0].positions
    )
    with pytest.raises(PluginError, match="unknown filter .nope."):
        FilterChain.from_config({"nope": {}})


def test_a_step_with_dims_runs_only_on_those_dimensions(tmp_path) -> None:
    """``preprocess=auto`` (the default): the SVD plane step runs on 3-D recordings and is left
    out for 2-D drawings, and a saved chain reloads with the steps that ran."""
    config = yaml.safe_load((ROOT / "conf" / "preprocess" / "auto.yaml").read_text())["filters"]
    flat = HandwritingDataset(n_demos=2).load()
    chain = FilterChain.from_config(config)
    out = chain.fit_transform(flat)
    assert out.n_dims == 2 and chain.skipped == [("svd_plane", 2)]
    assert [name for name, _ in chain] == ["mad", "resample", "normalize"]
    chain.save(tmp_path / "state.npz")
    again = FilterChain.from_config(config)
    again.load(tmp_path / "state.npz")
    np.testing.assert_array_equal(
        again.forward(flat[0].positions), chain.forward(flat[0].positions)
    )
    recorded = FilterChain.from_config(config)
    assert recorded.fit_transform(HandwritingDataset(n_demos=2, as_3d=True).load()).n_dims == 2
    assert recorded.skipped == [] and recorded.find("svd_plane") is not None
    # A state that left out a step without dims is another chain's.
    plain = FilterChain.from_config({k: v for k, v in config.items() if k != "mad"})
    plain.fit_transform(flat)
    plain.save(tmp_path / "plain.npz")
    with pytest.raises(CheckpointError, match="written by the chain"):
        FilterChain.from_config(config).load(tmp_path / "plain.npz")
    for bad in ("3", [], [0], [True], {"a": 3}):
        with pytest.raises(ConfigError, match="dims must be a list"):
            FilterChain.from_config({"svd_plane": {"dims": bad}})


def test_the_default_preprocessing_takes_2d_data(tmp_path) -> None:
    """``lfdkit dataset=lasa`` with the default config (3-D chain) runs on 2-D data."""
    from lfdkit.config import compose as compose_config
    from lfdkit.pipeline import Pipeline

    config = compose_config(
        ["dataset=lasa", "learner=mean", "robot=none", "generaliser=none", "report.figures=false"]
    )
    result = Pipeline.from_config(config, tmp_path / "run").run()
    assert result.metrics["reproduction"]["dtw"] > 0
    rebuilt = Pipeline.from_run_dir(tmp_path / "run")
    assert [name for name, _ in rebuilt.chain] == ["mad", "resample", "normalize"]

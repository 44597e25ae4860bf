"""``lfdkit record``: demonstrations written by a robot, read by the ``files`` dataset."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from lfdkit.datasets.files import FilesDataset
from lfdkit.datasets.handwriting import corrupt
from lfdkit.errors import ConfigError
from lfdkit.filters.chain import FilterChain
from lfdkit.robots.record import main
from lfdkit.types import DemoSet

ROOT = Path(__file__).resolve().parents[1]


def test_corrupt_adds_noise_and_the_asked_share_of_spikes() -> None:
    clean = np.zeros((20000, 3))
    reading = corrupt(clean, np.random.default_rng(0), 0.2, 0.01, 10.0)
    jump = np.linalg.norm(reading, axis=1)
    spikes = jump > 5.0
    assert spikes.mean() == pytest.approx(0.01, abs=0.002)
    assert jump[spikes].min() > 10.0 - 1.5 and jump[spikes].max() < 20.0 + 1.5
    assert reading[~spikes].std() == pytest.approx(0.2, rel=0.03)


def test_kinematic_recording_is_a_files_dataset(tmp_path: Path, capsys) -> None:
    out = tmp_path / "demos"
    argv = [str(out), "--robot", "kinematic", "--labels", "L", "7", "--n-demos", "2"]
    assert main([*argv, "--spike-rate", "0.0", "--sensor-noise-mm", "0.1"]) == 0
    names = sorted(p.name for p in out.glob("*.npz"))
    assert names == ["7_00.npz", "7_01.npz", "L_00.npz", "L_01.npz"]
    assert "4 demonstrations" in capsys.readouterr().out
    with np.load(out / "L_00.npz") as archive:
        assert archive["positions"].shape[1] == 3 and str(archive["label"]) == "L"
        noise = archive["positions"] - archive["true_positions"]
        assert noise.std() == pytest.approx(0.1, rel=0.2)
        np.testing.assert_allclose(archive["true_positions"], archive["commanded"])  # ideal arm
        assert np.all(np.diff(archive["times"]) > 0)
    demos = FilesDataset(str(out), units="mm").load()
    assert demos.labels == ["7", "L"] and demos.n_dims == 3 and len(demos) == 4
    settings = json.loads((out / "recording.json").read_text())
    assert settings["robot"]["timing"] == "demonstration" and len(settings["demos"]) == 4


def test_recording_refuses_a_folder_with_other_demonstrations(tmp_path: Path) -> None:
    np.save(tmp_path / "mine.npy", np.zeros((10, 2)))
    with pytest.raises(ConfigError, match="mine.npy"):
        main([str(tmp_path), "--robot", "kinematic", "--labels", "L", "--n-demos", "1"])
    (tmp_path / "mine.npy").unlink()
    argv = [str(tmp_path), "--robot", "kinematic", "--labels", "L", "--n-demos", "1"]
    assert main(argv) == 0
    with pytest.raises(ConfigError, match="--overwrite"):
        main(argv)
    assert main([*argv, "--overwrite"]) == 0


def test_recording_options_are_checked(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no handwriting template"):
        main([str(tmp_path), "--robot", "kinematic", "--labels", "?"])
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        main([str(tmp_path), "--robot", "kinematic", "--set", "max_speed"])
    with pytest.raises(ConfigError, match="has no parameter 'colour'"):
        main([str(tmp_path), "--robot", "kinematic", "--set", "colour=1"])


@pytest.mark.slow
def test_ur5e_recording_is_cleaned_by_the_3d_chain(tmp_path: Path) -> None:
    orientation = [20.0, -15.0, 90.0]
    argv = [str(tmp_path), "--labels", "L", "--n-demos", "2", "--duration-s", "1.5"]
    argv += ["--spike-rate", "0.03", "--orientation-deg", *map(str, orientation)]
    assert main(argv) == 0
    demos = FilesDataset(str(tmp_path), units="mm").load()
    with np.load(tmp_path / "L_00.npz") as archive:
        truth = archive["true_positions"]
        raw_error = np.linalg.norm(archive["positions"] - truth, axis=1)
    assert raw_error.max() > 10.0  # the spikes are there

    steps = yaml.safe_load((ROOT / "conf" / "preprocess" / "robot3d.yaml").read_text())["filters"]
    chain = FilterChain.from_config({"mad": steps["mad"], "svd_plane": steps["svd_plane"]})
    mad, plane = chain.steps[0][1], chain.steps[1][1]
    clipped = mad.fit_transform(demos)
    cleaned_error = np.linalg.norm(clipped[0].positions - truth, axis=1)
    assert np.sqrt(np.mean(cleaned_error**2)) < 0.5 * np.sqrt(np.mean(raw_error**2))
    assert np.median(cleaned_error) < 0.4  # mm: the sensor noise (0.15 per axis) is left

    flat = plane.fit_transform(clipped)
    assert isinstance(flat, DemoSet) and flat.n_dims == 2
    normal = Rotation.from_euler("xyz", orientation, degrees=True).as_matrix()[:, 2]
    assert np.degrees(np.arccos(abs(plane.normal @ normal))) < 2.0  # the board is tilted 25
    assert plane.residual_rms < 0.5


@pytest.mark.slow
def test_table3_draws_recordings_in_the_world_frame(tmp_path: Path, cfg) -> None:
    from lfdkit.pipeline import Pipeline

    recordings = tmp_path / "recordings"
    argv = [str(recordings), "--robot", "kinematic", "--n-demos", "3"]
    assert main(argv) == 0
    config = cfg(
        "experiment=table3",
        "learner=mean",  # the frames are the point here, not the learner
        "label=X",
        "variant=turned",
        "robot=kinematic",
        f"dataset.path={recordings}",
    )
    start = np.asarray(config.tasks.X.turned.start, dtype=float)
    assert list(config.task.start) == list(start)
    result = Pipeline.from_config(config, tmp_path / "run").run()
    executed = result.trajectories["executed"]
    np.testing.assert_allclose(executed[0], start / 1000.0, atol=1e-9)  # mm on the board -> m
    robot = result.metrics["robot"]
    assert robot["tracking_rms_mm"] == 0.0
    assert 0.8 < robot["demo_dca"] <= 1.0 and robot["demo_procrustes"] < 0.6
    assert (tmp_path / "run" / "figures" / "robot.png").is_file()

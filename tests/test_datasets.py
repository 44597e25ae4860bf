from __future__ import annotations

import numpy as np
import pytest

from lfdkit.datasets.files import FilesDataset
from lfdkit.datasets.handwriting import TEMPLATES, HandwritingDataset, template
from lfdkit.datasets.lasa import SHAPES, LasaDataset
from lfdkit.errors import ConfigError, DataError


def test_handwriting_every_character_is_seeded_and_varied() -> None:
    shapes = sorted(TEMPLATES)
    assert {"0", "1", "2", "3", "4", "5", "6", "7", "8", "9", "A", "G", "X"} <= set(shapes)
    demos = HandwritingDataset(shape=shapes, n_demos=3, n_points=300).load()
    again = HandwritingDataset(shape=shapes, n_demos=3, n_points=300).load()
    assert len(demos) == 3 * len(shapes) and demos.labels == shapes
    for a, b in zip(demos, again, strict=True):
        np.testing.assert_array_equal(a.positions, b.positions)
    first, second = demos.with_label("7")[0], demos.with_label("7")[1]
    gap = np.abs(first.positions - second.positions).max()
    assert 0.3 < gap < 8.0  # varied, yet the same character (40 mm tall)
    path = template("7", 300)
    assert np.ptp(path[:, 1]) == pytest.approx(40.0, rel=0.01)


def test_handwriting_without_variation_is_the_template() -> None:
    demo = HandwritingDataset(shape="A", n_demos=1, n_points=500, variation=0.0).load()[0]
    path = template("A", 4000)
    nearest = np.min(np.linalg.norm(demo.positions[:, None] - path[None], axis=2), axis=1)
    assert nearest.max() < 0.05


def test_handwriting_3d_recording_lies_in_the_tilted_plane() -> None:
    dataset = HandwritingDataset(n_demos=2, as_3d=True, spike_rate=0.0, sensor_noise_mm=0.0)
    demos = dataset.load()
    normal = dataset.plane_rotation()[:, 2]
    offsets = (demos[0].positions - dataset.plane_origin_mm) @ normal
    assert demos.n_dims == 3 and np.abs(offsets).max() < 1e-9
    noisy = HandwritingDataset(n_demos=2, as_3d=True, spike_rate=0.01).load()
    jumps = np.linalg.norm(noisy[0].positions - demos[0].positions, axis=1)
    assert (jumps > 10).sum() >= 3  # spikes planted on top of the same motion


def test_handwriting_rejects_unknown_character() -> None:
    with pytest.raises(ConfigError, match="available"):
        HandwritingDataset(shape="?")


def test_lasa_all_shapes_load() -> None:
    assert len(SHAPES) == 30
    for shape in SHAPES:
        demos = LasaDataset(shape=shape).load()
        assert len(demos) >= 4 and demos.n_dims == 2 and demos[0].n_points == 1000
        assert demos.labels == [shape] and demos.units == "lasa"
    goal = LasaDataset(shape="Sshape").load()
    assert np.allclose([d.goal for d in goal], 0.0, atol=1.0)  # every LASA demo ends at the origin


def test_lasa_unknown_shape_lists_the_30_names() -> None:
    with pytest.raises(ConfigError) as err:
        LasaDataset(shape="SShape")
    message = str(err.value)
    assert "Did you mean 'Sshape'" in message and all(s in message for s in SHAPES)


def test_files_dataset_reads_csv_npy_npz(tmp_path) -> None:
    positions = np.column_stack([np.linspace(0, 1, 20), np.linspace(0, 2, 20)])
    lines = ["t,x,y"] + [f"{0.1 * i},{x},{y}" for i, (x, y) in enumerate(positions)]
    (tmp_path / "A_01.csv").write_text("\n".join(lines) + "\n")
    np.save(tmp_path / "A_02.npy", positions)
    (tmp_path / "sub").mkdir()
    np.savez(tmp_path / "sub" / "x.npz", positions=positions, times=np.arange(20) / 5.0, label="B")
    demos = FilesDataset(path=str(tmp_path), units="mm", rate_hz=10.0).load()
    assert [d.label for d in demos] == ["A", "A", "B"]
    np.testing.assert_allclose(demos[0].positions, positions)
    np.testing.assert_allclose(demos[0].times, 0.1 * np.arange(20))
    np.testing.assert_allclose(demos[1].times, 0.1 * np.arange(20))
    assert demos.units == "mm"


def test_files_dataset_errors_name_the_file(tmp_path) -> None:
    with pytest.raises(DataError, match="no .csv, .npy or .npz files"):
        FilesDataset(path=str(tmp_path)).load()
    (tmp_path / "bad.csv").write_text("1,2\n3,4\nx,y\n5,6\n")
    with pytest.raises(DataError, match="bad.csv"):
        FilesDataset(path=str(tmp_path)).load()
    (tmp_path / "bad.csv").write_text("x,y\n1,2\nx,y\n5,6\n")
    with pytest.raises(DataError, match=r"bad.csv.*only the first row may be a header"):
        FilesDataset(path=str(tmp_path)).load()
    (tmp_path / "bad.csv").unlink()
    nan = np.ones((5, 2))
    nan[2, 0] = np.nan
    np.save(tmp_path / "nan.npy", nan)
    with pytest.raises(DataError, match=r"nan.npy has NaN or inf in sample 3 of 5"):
        FilesDataset(path=str(tmp_path)).load()
    with pytest.raises(DataError, match="does not exist"):
        FilesDataset(path=str(tmp_path / "missing")).load()
    with pytest.raises(ConfigError, match="dataset.path"):
        FilesDataset()

"""lfdkit export: a run's trajectory as CSV or JSON for a real arm's software."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli

from lfdkit.errors import ConfigError, DataError, OutputError
from lfdkit.export import export
from lfdkit.pipeline import Pipeline
from lfdkit.report import read


def _rows(path: Path) -> tuple[list[str], np.ndarray]:
    with path.open() as stream:
        reader = csv.reader(stream)
        header = next(reader)
        return header, np.array([[float(v) for v in row] for row in reader])


def test_a_robot_runs_commanded_and_executed_path_with_velocities(cfg, tmp_path: Path) -> None:
    run = tmp_path / "run"
    Pipeline.from_config(cfg("robot=kinematic", "generaliser=affine"), run).run()
    _, saved = read(run)
    (cartesian,) = export(run)
    header, rows = _rows(cartesian)
    assert header[:7] == ["time_s", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s"]
    np.testing.assert_allclose(rows[:, 1:4], saved["commanded"], atol=1e-8)
    np.testing.assert_allclose(rows[:, 7:10], saved["executed"], atol=1e-8)
    assert rows[0, 0] == 0.0 and np.all(np.diff(rows[:, 0]) > 0)
    # the velocity integrates back to the path (trapezoids over the time stamps)
    moved = np.trapz(rows[:, 4:7], rows[:, 0], axis=0)
    np.testing.assert_allclose(moved, rows[-1, 1:4] - rows[0, 1:4], atol=2e-4)
    (document,) = export(run, "json", tmp_path / "json")
    loaded = json.loads(document.read_text())
    assert loaded["format"] == "lfdkit-trajectory/1" and loaded["cartesian"]["frame"] == "world"
    np.testing.assert_allclose(loaded["cartesian"]["positions"], saved["commanded"], atol=1e-12)
    assert loaded["joint_trajectory"] is None  # the kinematic robot has no joints


def test_a_run_without_robot_exports_its_plan_and_bad_input_is_one_line(
    cfg, tmp_path: Path
) -> None:
    run = tmp_path / "run"
    Pipeline.from_config(cfg(), run).run()
    _, saved = read(run)
    (cartesian,) = export(run, out=tmp_path / "out")
    header, rows = _rows(cartesian)
    assert header == ["time_s", "x_mm", "y_mm", "vx_mm_s", "vy_mm_s"]
    np.testing.assert_allclose(rows[:, 1:3], saved["generated"], atol=1e-6)
    with pytest.raises(ConfigError, match="format='xml': use one of csv, json"):
        export(run, "xml")
    with pytest.raises(DataError, match="is not an lfdkit run directory"):
        export(tmp_path / "nothing")
    with pytest.raises(OutputError, match="cannot write the export into /proc/lfdkit"):
        export(run, out="/proc/lfdkit/export")
    done = run_cli(["export", str(run), "fromat=json"], tmp_path, base=())
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        "lfdkit: error: lfdkit export has no key 'fromat'. Did you mean 'format'? usage: "
        "lfdkit export RUN_DIR [format=csv|json] [out=DIR]"
    ]


@pytest.mark.slow
def test_the_ur5es_joint_trajectory_is_exported(cfg, tmp_path: Path) -> None:
    pytest.importorskip("robosuite", reason="sim extra: pip install 'lfdkit[sim]'")
    run = tmp_path / "run"
    Pipeline.from_config(cfg("robot=ur5e", "generaliser=affine"), run).run()
    _, saved = read(run)
    joints = saved["executed_joints"]
    assert joints.shape == (len(saved["executed"]), 6)
    cartesian, joint_file = export(run)
    header, rows = _rows(joint_file)
    assert header[1] == "shoulder_pan_joint_rad" and header[-1] == "wrist_3_joint_rad_s"
    np.testing.assert_allclose(rows[:, 1:7], joints, atol=1e-8)
    assert np.ptp(joints, axis=0).max() > 0.05  # the arm moved to draw
    (document,) = export(run, "json", tmp_path / "json")
    points = json.loads(document.read_text())["joint_trajectory"]["points"]
    assert len(points) == len(joints) and points[-1]["time_from_start"]["sec"] >= 1
    stamps = [p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"] for p in points]
    assert all(0 <= p["time_from_start"]["nanosec"] < 1_000_000_000 for p in points)
    np.testing.assert_allclose(stamps, rows[:, 0], atol=2e-9)  # joints.csv's time_s
    assert len(points[0]["positions"]) == len(points[0]["velocities"]) == 6


def test_an_export_never_mixes_runs_nor_sends_bad_numbers(cfg, tmp_path: Path) -> None:
    """An earlier export's files go before a new one is written; a trajectories file with NaN,
    time stamps that do not increase, or an older layout is refused, naming it."""
    run = tmp_path / "run"
    Pipeline.from_config(cfg(), run).run()
    (run / "export").mkdir()
    (run / "export" / "joints.csv").write_text("time_s\n0\n")  # left by an earlier UR5e run
    export(run)
    assert sorted(p.name for p in (run / "export").iterdir()) == ["cartesian.csv"]
    with pytest.raises(ConfigError, match="out= is empty"):
        export(run, out="")
    saved = dict(np.load(run / "trajectories.npz"))
    for name, damage in {
        "nan": lambda s: s["generated"].__setitem__((3, 0), np.nan),
        "times": lambda s: s.__setitem__("generated_times", s["generated_times"][::-1].copy()),
        "older": lambda s: s.pop("generated_times"),
    }.items():
        copy = {key: value.copy() for key, value in saved.items()}
        damage(copy)
        np.savez(run / "trajectories.npz", **copy)
        with pytest.raises(DataError, match="trajectories.npz"):
            export(run)
        assert name

"""Multiruns through Hydra's launcher plugins: joblib, submitit_local and Ray.

Each sweep is the table1 experiment with the mean learner on LASA shapes. Every job's report
must hold the numbers an in-process run of the same overrides gives (the launcher changes
nothing), the summary must add those reports up, and a job that fails must be named while
the others finish. The example plugin ``lfdkit:plugins/savgol.py`` is named in the config only, so a
worker has it only if the job loads it itself.
"""

from __future__ import annotations

import csv
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import compose, run_cli

from lfdkit.pipeline import Pipeline

pytestmark = pytest.mark.slow

SWEEP = [
    "experiment=table1",
    "learner=mean",
    "representation=bezier",
    "report.figures=false",
    "plugins=[lfdkit:plugins/savgol.py]",
    "+preprocess.filters.savgol.window=21",
    "hydra/callbacks=lfdkit",
]


def job_dirs(sweep_dir: Path) -> list[Path]:
    return sorted((p for p in sweep_dir.iterdir() if (p / ".hydra").is_dir()), key=lambda p: p.name)


def check_reports(sweep_dir: Path, n_jobs: int) -> dict[str, dict]:
    """Every job's metrics equal an in-process run of its overrides; ``{job: metrics}``."""
    jobs = job_dirs(sweep_dir)
    assert [j.name for j in jobs] == [str(i) for i in range(n_jobs)]
    reports = {}
    for job in jobs:
        metrics = json.loads((job / "metrics.json").read_text())
        overrides = yaml.safe_load((job / ".hydra" / "overrides.yaml").read_text())
        expected = Pipeline.from_config(compose(overrides)).run().metrics
        assert metrics["label"] == expected["label"]
        for name, value in expected["reproduction"].items():
            assert metrics["reproduction"][name] == pytest.approx(value, rel=1e-9), (job, name)
        with np.load(job / "trajectories.npz") as saved:
            assert saved["generated"].shape == (200, 2)
        ran = yaml.safe_load((job / "config.yaml").read_text())
        assert "savgol" in ran["preprocess"]["filters"]  # an unloaded plugin fails the job
        reports[job.name] = metrics
    return reports


def check_summary(sweep_dir: Path, reports: dict[str, dict], n_failed: int = 0) -> None:
    """summary.md/jobs.csv/summary.csv count every job and average their DTW per sigma."""
    text = (sweep_dir / "summary.md").read_text()
    n_jobs = len(reports) + n_failed
    assert f"{len(reports)} of {n_jobs} jobs finished." in text
    with (sweep_dir / "jobs.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    assert sorted(r["job"] for r in rows if r["status"] == "ok") == sorted(reports)
    with (sweep_dir / "summary.csv").open() as stream:
        (row,) = list(csv.DictReader(stream))
    sigmas = {r["job"]: r["preprocess.filters.noise.sigma"] for r in rows}
    for sigma in set(sigmas[job] for job in reports):
        dtw = [m["reproduction"]["dtw"] for job, m in reports.items() if sigmas[job] == sigma]
        assert float(row[f"DTW (sigma={sigma}) mean"]) == pytest.approx(np.mean(dtw), rel=1e-9)
        assert int(row[f"DTW (sigma={sigma}) n"]) == len(dtw)
    assert (sweep_dir / "summary_grid.png").stat().st_size > 0


def test_joblib_four_jobs(tmp_path: Path) -> None:
    sweep_dir = tmp_path / "sweep"
    done = run_cli(
        [
            "-m",
            "hydra/launcher=joblib",
            "hydra.launcher.n_jobs=2",
            *SWEEP,
            "dataset.shape=Angle,GShape",
            "preprocess.filters.noise.sigma=0.0,3.0",
            f"hydra.sweep.dir={sweep_dir}",
        ],
        tmp_path,
    )
    assert done.returncode == 0, done.stderr
    assert "Joblib.Parallel(n_jobs=2" in done.stdout + done.stderr
    check_summary(sweep_dir, check_reports(sweep_dir, 4))
    # Jobs write into their own folders only; the sweep dir holds them and the summary.
    assert [p.name for p in tmp_path.iterdir()] == ["sweep"]
    summary_files = {"multirun.yaml", "summary.md", "summary.csv", "jobs.csv", "summary_grid.png"}
    summary_files.add(".lfdkit.sweep.json")  # which multirun owns the sweep dir
    assert {p.name for p in sweep_dir.iterdir()} == {"0", "1", "2", "3", *summary_files}


def test_submitit_local_four_jobs(tmp_path: Path) -> None:
    sweep_dir = tmp_path / "sweep"
    done = run_cli(
        [
            "-m",
            "hydra/launcher=submitit_local",
            "hydra.launcher.timeout_min=5",
            *SWEEP,
            "dataset.shape=Angle,Sshape",
            "preprocess.filters.noise.sigma=0.0,3.0",
            f"hydra.sweep.dir={sweep_dir}",
        ],
        tmp_path,
    )
    assert done.returncode == 0, done.stderr
    assert len(list((sweep_dir / ".submitit").glob("*/*_result.pkl"))) == 4
    check_summary(sweep_dir, check_reports(sweep_dir, 4))


def test_a_failed_job_is_named_and_the_others_finish(tmp_path: Path) -> None:
    sweep_dir = tmp_path / "sweep"
    done = run_cli(
        [
            "-m",
            "hydra/launcher=joblib",
            "hydra.launcher.n_jobs=2",
            *SWEEP,
            "dataset.shape=Angle,Sshap,GShape",
            "preprocess.filters.noise.sigma=0.0",
            f"hydra.sweep.dir={sweep_dir}",
        ],
        tmp_path,
    )
    assert done.returncode == 2
    (line,) = [x for x in done.stderr.splitlines() if x.startswith("lfdkit: error:")]
    assert "1 of 3 jobs" in line and "1 (dataset.shape=Sshap)" in line
    assert "Did you mean 'Sshape'" in (sweep_dir / "1" / "error.txt").read_text()
    assert not (sweep_dir / "1" / "metrics.json").exists()
    assert "Traceback" not in done.stderr
    reports = {
        name: json.loads((sweep_dir / name / "metrics.json").read_text()) for name in ("0", "2")
    }
    assert [m["label"] for m in reports.values()] == ["Angle", "GShape"]
    check_summary(sweep_dir, reports, n_failed=1)
    (failed_line,) = [
        x for x in (sweep_dir / "summary.md").read_text().splitlines() if x.startswith("- job 1 ")
    ]
    assert "dataset.shape=Sshap" in failed_line and "failed: ConfigError" in failed_line


# -- Ray -------------------------------------------------------------------------------------


def free_ports(n: int) -> list[int]:
    sockets = [socket.socket() for _ in range(n)]
    for s in sockets:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in sockets]
    for s in sockets:
        s.close()
    return ports


def group_pids(pgid: int) -> list[int]:
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid:
            pids.append(int(stat.parent.name))
    return pids


LOOPBACK = {"0100007F", "0000000000000000FFFF00000100007F", "00000000000000000000000001000000"}


def listening_addresses(pids: list[int]) -> set[str]:
    """Hex local addresses (as in /proc/net/tcp*) of the TCP sockets ``pids`` listen on."""
    inodes = set()
    for pid in pids:
        for fd in Path(f"/proc/{pid}/fd").glob("*"):
            try:
                target = os.readlink(fd)
            except OSError:
                continue
            if target.startswith("socket:["):
                inodes.add(target[8:-1])
    addresses = set()
    for table in (Path("/proc/net/tcp"), Path("/proc/net/tcp6")):
        if not table.is_file():  # no IPv6
            continue
        for line in table.read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A" and fields[9] in inodes:  # 0A: LISTEN
                addresses.add(fields[1].split(":")[0])
    return addresses


@pytest.fixture
def ray_cluster(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[tuple[str, int]]:
    """A one-node Ray cluster on 127.0.0.1, started and stopped here: ``(address, pgid)``."""
    pytest.importorskip("hydra_plugins.hydra_ray_launcher")
    if not Path("/proc/net/tcp").is_file():
        pytest.skip("needs Linux /proc to check the addresses Ray listens on")
    # Loopback only (Ray's Windows/macOS behaviour; on Linux it would bind every interface),
    # and a token of our own instead of one written to ~/.ray.
    monkeypatch.setenv("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    monkeypatch.setenv("RAY_USAGE_STATS_ENABLED", "0")
    monkeypatch.setenv("RAY_AUTH_MODE", "token")
    monkeypatch.setenv("RAY_AUTH_TOKEN", secrets.token_hex(32))
    temp_dir = tempfile.mkdtemp(prefix="lfdray", dir="/tmp")  # Ray's socket paths: <= 107 bytes
    gcs_port, client_port, agent_port = free_ports(3)
    cluster_cwd = tmp_path / "cluster"
    cluster_cwd.mkdir()
    log_file = (tmp_path / "ray.log").open("w")
    ray = Path(sys.executable).with_name("ray")
    head = subprocess.Popen(
        [
            str(ray),
            "start",
            "--head",
            "--block",
            "--node-ip-address=127.0.0.1",
            f"--port={gcs_port}",
            f"--ray-client-server-port={client_port}",
            f"--dashboard-agent-listen-port={agent_port}",
            "--num-cpus=2",
            "--include-dashboard=false",
            "--disable-usage-stats",
            f"--temp-dir={temp_dir}",
        ],
        cwd=cluster_cwd,
        stdout=log_file,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 90
        while "Ray runtime started" not in (tmp_path / "ray.log").read_text():
            assert head.poll() is None, (tmp_path / "ray.log").read_text()
            assert time.monotonic() < deadline, "Ray did not start in 90 s"
            time.sleep(0.5)
        yield f"127.0.0.1:{gcs_port}", head.pid
    finally:
        head.send_signal(signal.SIGTERM)  # `ray start --block` stops its processes on SIGTERM
        try:
            head.wait(timeout=60)
        finally:
            leftovers = group_pids(head.pid)
            for pid in leftovers:
                os.kill(pid, signal.SIGKILL)
            log_file.close()
            shutil.rmtree(temp_dir, ignore_errors=True)
        assert leftovers == [], "Ray processes outlived `ray start --block`"


def test_ray_launcher_on_a_local_cluster(tmp_path: Path, ray_cluster: tuple[str, int]) -> None:
    address, pgid = ray_cluster
    driver_cwd = tmp_path / "driver"
    driver_cwd.mkdir()
    sweep_dir = tmp_path / "sweep"
    ray = ["-m", "hydra/launcher=ray_cluster", f"hydra.launcher.ray.init.address={address}"]
    done = run_cli(
        [
            *ray,
            *SWEEP,
            "dataset.shape=Angle,GShape",
            "preprocess.filters.noise.sigma=3.0",
            f"hydra.sweep.dir={sweep_dir}",
        ],
        driver_cwd,
        timeout=240,
    )
    assert done.returncode == 0, done.stderr
    assert f"Connecting to existing Ray cluster at address: {address}" in done.stderr
    check_summary(sweep_dir, check_reports(sweep_dir, 2))
    addresses = listening_addresses(group_pids(pgid))
    assert addresses and addresses <= LOOPBACK, addresses
    # A relative sweep dir is relative to each worker's cwd (the cluster's, here): the jobs'
    # reports are not where the driver looks, and the multirun says so.
    lost = run_cli([*ray, *SWEEP, "dataset.shape=Angle", "hydra.sweep.dir=rel"], driver_cwd)
    assert lost.returncode == 2
    assert "needs an absolute hydra.sweep.dir" in lost.stderr
    assert (tmp_path / "cluster" / "rel" / "0" / "metrics.json").is_file()

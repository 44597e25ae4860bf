"""Fault: several runs and multiruns writing under one output root at the same time.

Run dirs carry a random run id after the time stamp, so runs started in the same second get
their own folders; a run pointed at a folder another live run holds stops before writing.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from conftest import compose, run_cli, start_cli

from lfdkit import Pipeline, report
from lfdkit.config import register_resolvers

pytestmark = pytest.mark.slow

QUICK = ["report.figures=false", "timing_repeats=1"]


def _finish(jobs: list[subprocess.Popen[str]]) -> None:
    for job in jobs:
        _, stderr = job.communicate(timeout=300)
        assert job.returncode == 0, stderr


def _reports(root: Path) -> list[Path]:
    return sorted(p.parent for p in root.rglob("metrics.json"))


def test_runs_started_together_get_their_own_dirs(tmp_path: Path) -> None:
    seeds = (1, 2, 3)
    _finish([start_cli([*QUICK, f"seed={s}"], tmp_path) for s in seeds])
    runs = _reports(tmp_path / "outputs")
    assert len(runs) == len(seeds)  # before run ids, same-second runs shared one folder
    for run in runs:
        config = yaml.safe_load((run / "config.yaml").read_text())
        hydra_overrides = yaml.safe_load((run / ".hydra" / "overrides.yaml").read_text())
        assert f"seed={config['seed']}" in hydra_overrides  # each folder is one run's, whole
        assert report.read(run)[0]["status"] == "complete"
        assert not (run / report.LOCK_FILE).exists()
    assert sorted(yaml.safe_load((r / "config.yaml").read_text())["seed"] for r in runs) == [
        1,
        2,
        3,
    ]


def test_multiruns_started_together_keep_every_job(tmp_path: Path) -> None:
    _finish([start_cli(["-m", *QUICK, f"seed={a},{b}"], tmp_path) for a, b in ((1, 2), (3, 4))])
    sweeps = sorted((tmp_path / "outputs" / "multirun").glob("*/*"))
    assert len(sweeps) == 2
    seeds = []
    for sweep in sweeps:
        jobs = _reports(sweep)
        assert [j.name for j in jobs] == ["0", "1"]
        seeds.append(sorted(yaml.safe_load((j / "config.yaml").read_text())["seed"] for j in jobs))
    assert sorted(seeds) == [[1, 2], [3, 4]]


def test_a_held_dir_is_refused_and_left_untouched(tmp_path: Path) -> None:
    held = tmp_path / "shared"
    with report.claim(held):
        (held / "metrics.json").write_text('{"status": "complete", "mine": true}')
        done = run_cli([*QUICK, f"hydra.run.dir={held}"], tmp_path)
        assert done.returncode == 2
        (line,) = [x for x in done.stderr.splitlines() if x.startswith("lfdkit: error:")]
        assert "is being written by another lfdkit run" in line and f"pid {os.getpid()}" in line
        assert json.loads((held / "metrics.json").read_text())["mine"] is True
        assert not (held / "trajectories.npz").exists()
    assert not (held / report.LOCK_FILE).exists()


def test_a_lock_left_by_a_killed_run_is_taken_over(tmp_path: Path) -> None:
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    out = tmp_path / "run"
    out.mkdir()
    lock = {"pid": int(dead.stdout), "host": socket.gethostname(), "started": time.time()}
    (out / report.LOCK_FILE).write_text(json.dumps(lock))
    result = Pipeline.from_config(compose(QUICK)).run(out)
    assert result.metrics["status"] == "complete"
    assert not (out / report.LOCK_FILE).exists()


def test_run_ids_differ_between_configs_and_agree_within_one() -> None:
    from omegaconf import OmegaConf

    register_resolvers()
    first = OmegaConf.create({"a": "${lfdkit.run_id:}", "b": "${lfdkit.run_id:}"})
    second = OmegaConf.create({"a": "${lfdkit.run_id:}"})
    assert first.a == first.b and len(first.a) == 6
    assert first.a != second.a


CLAIMER = """
import json, sys, time
from pathlib import Path
from lfdkit import report
root, go, trials = Path(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
held = {}
for trial in range(trials):
    while time.time() < go + 0.5 * trial:  # every process claims at the same instant
        pass
    try:
        with report.claim(root / str(trial)):
            started = time.time()
            time.sleep(0.2)
            held[trial] = [started, time.time()]
    except report.DirectoryInUse:
        pass
print(json.dumps(held))
"""


def test_a_stale_lock_is_taken_over_by_one_process_only(tmp_path: Path) -> None:
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    trials = 20
    for trial in range(trials):
        out = tmp_path / str(trial)
        out.mkdir()
        stale = {"pid": int(dead.stdout), "host": socket.gethostname(), "started": 0.0}
        (out / report.LOCK_FILE).write_text(json.dumps(stale))
    go = time.time() + 3.0
    claimers = [
        subprocess.Popen(
            [sys.executable, "-c", CLAIMER, str(tmp_path), str(go), str(trials)],
            stdout=subprocess.PIPE,
            text=True,
        )
        for _ in range(8)
    ]
    held = [json.loads(c.communicate(timeout=120)[0]) for c in claimers]
    for trial in range(trials):
        spans = sorted(h[str(trial)] for h in held if str(trial) in h)
        assert spans, f"no process took over the stale lock of trial {trial}"
        for (_, end), (start, _) in zip(spans, spans[1:], strict=False):
            assert start >= end, f"two processes held run dir {trial} at once: {spans}"
        assert not (tmp_path / str(trial) / report.LOCK_FILE).exists()

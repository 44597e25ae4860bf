"""Wall-clock times of the commands the docs give a time for, measured in one run.

The README and the docs say how long their commands take ("in seconds", "about 20 s"); this
script runs each of them as a user would (a fresh ``lfdkit`` process in a scratch folder) and
prints a table of their times, with the machine, for docs/benchmarks.md. The times are of the
whole process (Python start, imports, composition, the run, the report); run it with nothing
else busy. ``--only NAME`` runs the named rows only; ``--skip-long`` leaves out the rows of
minutes (the default run, the whole table 2).

    python benchmarks/bench_commands.py
    python benchmarks/bench_commands.py --only quick --only debug_fast
"""

from __future__ import annotations

import argparse
import os
import platform
import shlex
import subprocess
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

#: ``(name, command, what the docs say, long)``: the documented commands and their claims.
COMMANDS = [
    ("quick", "lfdkit experiment=quick", "a few seconds (README)", False),
    ("debug_fast", "lfdkit debug=fast", "about 10 s (docs/run-tools.md)", False),
    (
        "table1_small",
        "lfdkit -m experiment=table1 learner=mean dataset.shape=Angle hydra.sweep.dir=t1",
        "in seconds (docs/paper.md)",
        False,
    ),
    (
        "table2_small",
        "lfdkit -m experiment=table2 learner=mean dataset.shape=GShape 'task.start=[-120,100]' "
        "'task.goal=[80,-60]' hydra.sweep.dir=t2",
        "in seconds (docs/paper.md)",
        False,
    ),
    (
        "moving_goal",
        "lfdkit -m experiment=moving_goal hydra.sweep.dir=mg",
        "docs/robots.md",
        False,
    ),
    (
        "tune_small",
        "lfdkit -m experiment=tune_gan hydra.sweeper.n_trials=4 learner.epochs=10 "
        "learner.min_epochs=1 hydra.sweep.dir=tune",
        "about 20 s (docs/sweeps.md)",
        False,
    ),
    ("table2_mean", "lfdkit -m experiment=table2 learner=mean hydra.sweep.dir=t2all", "", True),
    ("default", "lfdkit learner.progress=false", "1-2 minutes (README)", True),
]


def run(command: str, folder: Path) -> tuple[float, int]:
    """Seconds ``command`` took in ``folder`` and its exit code."""
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "HYDRA_FULL_ERROR": "0"}
    started = time.perf_counter()
    done = subprocess.run(
        shlex.split(command), cwd=folder, env=env, capture_output=True, text=True, check=False
    )
    if done.returncode:
        print(done.stderr[-2000:], file=sys.stderr)
    return time.perf_counter() - started, done.returncode


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", action="append", default=[], help="a row's name (repeatable)")
    parser.add_argument("--skip-long", action="store_true", help="leave out the rows of minutes")
    args = parser.parse_args()
    rows = [
        row
        for row in COMMANDS
        if (not args.only or row[0] in args.only) and not (args.skip_long and row[3])
    ]
    print(
        f"# {date.today()}, {platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}; whole processes, nothing else busy\n"
    )
    print("| command | seconds | what the docs said before |")
    print("|---|---|---|")
    with tempfile.TemporaryDirectory() as scratch:
        for name, command, claim, _ in rows:
            folder = Path(scratch) / name
            folder.mkdir()
            seconds, code = run(command, folder)
            shown = f"{seconds:.0f}" if code == 0 else f"failed ({code})"
            print(f"| `{command}` | {shown} | {claim} |", flush=True)


if __name__ == "__main__":
    main()

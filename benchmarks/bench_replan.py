"""Online re-planning against its peer: a goal that moves while the pen draws (issue 15).

For each letter and moving-goal variant of ``conf/experiment/moving_goal.yaml`` (static, drift,
jump, circle; a 1000-point path) the robot draws online with ``affine`` (the rest of the path
re-mapped by a similarity and re-timed at every tick) and its peer ``dmp`` (movement_primitives'
DMP stepped with ``configure(goal_y=...)`` at every tick), each also with ``predict_goal`` (the
goal extrapolated to the path's end). Printed side by side: re-plan time per tick (median and
p99 over every tick of every repeat, wall clock; and the p99 in process CPU time, which leaves
out preemption by other processes), final goal error, shape error of the executed path
(Procrustes against the trajectory, and its ratio to the same method's static-goal run),
largest command step over the speed limit's, largest acceleration and jerk of the command,
tracking RMS, and the dmp/affine ratio of each.

    python benchmarks/bench_replan.py [--robot kinematic|ur5e] [--letters 7 G] [--rate 50]
                                      [--repeats 3] [--threads 1]
"""

from __future__ import annotations

import argparse
import importlib.metadata
import os
import platform
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: (robot.replan, robot.predict_goal): each re-planner with and without the goal's prediction.
METHODS = (("affine", False), ("dmp", False), ("affine", True), ("dmp", True))
#: (label, key of robot.online or robot, format)
COLUMNS = (
    ("p50 ms", "replan_ms_median", "{:.3f}"),
    ("p99 ms", "replan_ms_p99", "{:.3f}"),
    ("p99 cpu ms", "replan_cpu_ms_p99", "{:.3f}"),
    ("goal mm", "final_goal_error_mm", "{:.3f}"),
    ("shape", "shape_procrustes", "{:.4f}"),
    ("shape/static", "shape_vs_static", "{:.2f}"),
    ("step/limit", "step_vs_limit", "{:.3f}"),
    ("acc m/s2", "max_acceleration", "{:.2f}"),
    ("jerk m/s3", "max_jerk", "{:.0f}"),
    ("track mm", "tracking_rms_mm", "{:.3f}"),
)


def _versions(robot: str) -> str:
    names = ["numpy", "movement_primitives"] + (["mujoco", "robosuite"] if robot == "ur5e" else [])
    return ", ".join(f"{n} {importlib.metadata.version(n.replace('_', '-'))}" for n in names)


def variants() -> dict[str, dict[str, object]]:
    """The experiment's goal motions as robot parameters (one source of truth with the sweep)."""
    import yaml

    spec = yaml.safe_load((ROOT / "conf" / "experiment" / "moving_goal.yaml").read_text())
    period = spec["robot"]["goal_period_s"]
    return {
        name: {
            "goal_motion": variant["motion"],
            "goal_velocity": variant["velocity"],
            "goal_jump_s": variant["jump_s"],
            "goal_offset": variant["offset"],
            "goal_radius": variant["radius"],
            "goal_period_s": period,
        }
        for name, variant in spec["variants"].items()
    }


def run(robot_name: str, letter: str, rate: int, repeats: int) -> dict[tuple[str, str], dict]:
    """Every variant x method on ``letter``: the online metrics, re-plan times pooled."""
    import numpy as np

    from lfdkit.datasets.handwriting import template
    from lfdkit.registry import ROBOTS
    from lfdkit.types import Demonstration

    demo = Demonstration.from_positions(template(letter, 1000, 40.0), label=letter, units="mm")
    extra = {"camera_frames": 0} if robot_name == "ur5e" else {}
    shared_sim = None
    results = {}
    for variant, params in variants().items():
        for method, predict in METHODS:
            robot = ROBOTS.build(
                robot_name,
                {
                    **extra,
                    "control_freq": rate,
                    "replan": method,
                    "predict_goal": predict,
                    **params,
                },
            )
            if shared_sim is not None:
                robot._sim = shared_sim  # one simulated cell for every run
            replan_ms, replan_cpu_ms = [], []
            for _ in range(repeats):
                execution = robot.execute(demo)
                replan_ms.append(1000.0 * execution.online.replan_s)
                replan_cpu_ms.append(1000.0 * execution.online.replan_cpu_s)
            shared_sim = getattr(robot, "_sim", None)
            pooled = np.concatenate(replan_ms)
            online = execution.info["online"]
            results[variant, _label(method, predict)] = {
                **online,
                "replan_ms_median": float(np.median(pooled)),
                "replan_ms_p99": float(np.percentile(pooled, 99)),
                "replan_cpu_ms_p99": float(np.percentile(np.concatenate(replan_cpu_ms), 99)),
                "step_vs_limit": online["max_step_mm"] / online["step_limit_mm"],
                "tracking_rms_mm": execution.info["tracking_rms_mm"],
            }
    for (_, label), row in results.items():
        static = results["static", label]["shape_procrustes"]
        row["shape_vs_static"] = row["shape_procrustes"] / static if static > 0 else float("nan")
    return results


def _label(method: str, predict: bool) -> str:
    return f"{method}+pred" if predict else method


def print_table(letter: str, results: dict[tuple[str, str], dict]) -> None:
    header = f"{'variant':8s} {'method':11s} " + " ".join(f"{c[0]:>12s}" for c in COLUMNS)
    print(f"\nletter {letter!r}, 1000 points")
    print(header)
    for variant in dict.fromkeys(t for t, _ in results):
        for method, predict in METHODS:
            row = results[variant, _label(method, predict)]
            cells = " ".join(f"{fmt.format(row[key]):>12s}" for _, key, fmt in COLUMNS)
            print(f"{variant:8s} {_label(method, predict):11s} {cells}")
        for predict in (False, True):
            affine = results[variant, _label("affine", predict)]
            dmp = results[variant, _label("dmp", predict)]
            ratios = [
                f"{dmp[key] / affine[key]:.2f}" if affine[key] else "inf" for _, key, _ in COLUMNS
            ]
            label = "dmp/affine" + ("+pred" if predict else "")
            print(f"{variant:8s} {label:11s} " + " ".join(f"{r:>12s}" for r in ratios))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", choices=["kinematic", "ur5e"], default="kinematic")
    parser.add_argument("--letters", nargs="+", default=["7", "G"])
    parser.add_argument("--rate", type=int, default=50, help="control ticks per second")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1, help="BLAS/OpenMP threads")
    args = parser.parse_args()
    for name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[name] = str(args.threads)
    from lfdkit.discovery import load_plugins

    load_plugins()
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} CPUs, python "
        f"{platform.python_version()}, {args.threads} thread(s); {_versions(args.robot)}"
    )
    print(
        f"robot {args.robot} at {args.rate} Hz; {args.repeats} repeats; re-plan times pooled "
        "over every tick; shape = Procrustes of the executed path against the trajectory"
    )
    for letter in args.letters:
        print_table(letter, run(args.robot, letter, args.rate, args.repeats))


if __name__ == "__main__":
    main()

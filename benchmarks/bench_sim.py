"""Speed of the simulated UR5e: scene build, simulation steps per second, time to write a letter.

Peers measured in the same run: bare ``mujoco.mj_step`` on the same model (what the controller
and robosuite's bookkeeping cost on top of the physics), and the ``kinematic`` robot (what the
simulation costs on top of mapping, timing and scoring).

    python benchmarks/bench_sim.py [--letters A G X] [--frames 16]
"""

from __future__ import annotations

import argparse
import importlib.metadata
import os
import platform
import time

import numpy as np

from lfdkit.datasets.handwriting import template
from lfdkit.discovery import load_plugins
from lfdkit.registry import ROBOTS
from lfdkit.types import Demonstration


def _versions() -> str:
    names = ("robosuite", "mujoco", "numpy")
    return ", ".join(f"{n} {importlib.metadata.version(n)}" for n in names)


def bare_mujoco_rate(model, data, seconds: float = 2.0) -> float:
    """``mj_step`` calls per second on ``model`` with zero controls."""
    import mujoco

    data = type(data)(model)
    n_steps, started = 0, time.perf_counter()
    while time.perf_counter() - started < seconds:
        for _ in range(500):
            mujoco.mj_step(model, data)
        n_steps += 500
    return n_steps / (time.perf_counter() - started)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--letters", nargs="+", default=["A", "G", "X"])
    parser.add_argument("--frames", type=int, default=16, help="camera frames per letter")
    args = parser.parse_args()
    load_plugins()
    started = time.perf_counter()
    import lfdkit.robots._ur5e_sim  # noqa: F401  (sets MUJOCO_GL=egl unless it is set)

    imported = time.perf_counter() - started
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} CPUs, python {platform.python_version()}"
    )
    print(f"{_versions()}, MUJOCO_GL={os.environ['MUJOCO_GL']}")
    print(f"import robosuite + mujoco: {imported:.2f} s")
    robot = ROBOTS.build("ur5e", {"camera_frames": 0})
    kinematic = ROBOTS.build("kinematic")
    demos = [
        Demonstration.from_positions(template(label, 1000), label=label, units="mm")
        for label in args.letters
    ]
    robot.execute(demos[0])  # builds the scene, compiles robosuite's numba kernels
    sim = robot.sim
    print(f"scene build (first execution): {sim.create_s:.2f} s")
    bare = bare_mujoco_rate(sim.model, sim.data)

    print(
        f"\n{'letter':<7}{'sim s':>7}{'wall s':>8}{'x real':>8}{'steps/s':>9}"
        f"{'rms mm':>8}{'kinematic s':>13}{'ur5e/kin':>10}"
    )
    rates = []
    for demo in demos:
        started = time.perf_counter()
        execution = robot.execute(demo)
        wall = time.perf_counter() - started
        started = time.perf_counter()
        kinematic.execute(demo)
        kinematic_wall = time.perf_counter() - started
        info = execution.info
        rates.append(info["sim_steps_per_s"])
        print(
            f"{demo.label:<7}{info['duration_s']:>7.2f}{wall:>8.2f}{info['realtime_factor']:>8.1f}"
            f"{info['sim_steps_per_s']:>9.0f}{info['tracking_rms_mm']:>8.2f}"
            f"{kinematic_wall:>13.3f}{wall / kinematic_wall:>10.0f}"
        )
    mean_rate = float(np.mean(rates))
    print(
        f"\nbare mj_step: {bare:.0f} steps/s; drawing loop: {mean_rate:.0f} steps/s "
        f"({mean_rate / bare:.2f} of bare MuJoCo: OSC, robosuite bookkeeping, pen readout)"
    )

    if args.frames:
        robot = robot.replace(camera_frames=args.frames)
        execution = robot.execute(demos[0])
        per_frame = execution.info["render_s"] / args.frames
        print(
            f"camera: {args.frames} frames of {robot.frame_size[0]}x{robot.frame_size[1]} in "
            f"{execution.info['render_s']:.2f} s ({1000 * per_frame:.0f} ms per frame)"
        )


if __name__ == "__main__":
    main()

"""``lfdkit experiment=manipulation``: success rates of learnt skills on robosuite's tasks.

For each task (Lift, Stack, Door), the same recorded demonstrations (at most ``n_demos``, at
env seeds other than the placements') train every learner (gan, mean, dmp, promp) as a
:class:`~lfdkit.manipulation.skill.Skill` in task frames; each skill is planned at
``placements`` unseen object placements (env seeds ``placement_seed`` on) and executed on the
UR5e (:func:`lfdkit.manipulation.executor.execute`: every pose checked by inverse kinematics
first, then the absolute OSC), and robosuite's own ``_check_success()`` scores it. The
episodes run in ``n_jobs`` joblib workers with one thread each.

The run dir gets:

* ``summary.md`` / ``summary.csv``: success rate per task and learner with its Wilson 95 %
  interval, fit time s and generation time ms (median of the placements' plans);
* ``metrics.json``: the same numbers, the settings and the wall times;
* ``episodes.csv``: one line per episode (task, learner, seed, success, tracking, wall time,
  why it failed before moving: an unreachable pose named);
* ``trajectories.npz``: per episode ``<task>/<learner>/<seed>/<name>`` with ``times`` s,
  ``commanded_pos``, ``executed_pos`` m, ``commanded_quat``, ``executed_quat`` xyzw and
  ``joint_pos`` rad (the executed joint angles);
* ``demos/<task>.hdf5``: the demonstrations recorded for the run (unless given);
* ``videos/<task>.gif``: the first placement run by the first learner (with Pillow).
"""

from __future__ import annotations

import csv
import io
import logging
import math
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lfdkit.atomic import write_text
from lfdkit.errors import ConfigError, DataError
from lfdkit.schema import MAX_SEED

log = logging.getLogger(__name__)

#: The task names the config takes, and robosuite's.
TASK_NAMES = {"lift": "Lift", "stack": "Stack", "door": "Door"}
#: The quantile of the normal distribution for a 95 % interval.
Z_95 = 1.959963984540054
#: The settings of the ``manipulation`` node and their defaults.
DEFAULTS: dict[str, Any] = {
    "tasks": ["lift", "stack", "door"],
    "learners": ["gan", "mean", "dmp", "promp"],
    "learner_params": {},
    "placements": 50,
    "placement_seed": 1000,
    "n_demos": 10,
    "demo_seed": 0,
    "demos": None,
    "n_jobs": 2,
    "video": True,
    "frames": {},
}


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """The Wilson score interval ``(low, high)`` of a success rate of ``successes`` in ``n``
    trials (95 % by default); ``(0, 1)`` for ``n = 0``."""
    if n <= 0:
        return 0.0, 1.0
    rate = successes / n
    denominator = 1.0 + z * z / n
    centre = (rate + z * z / (2 * n)) / denominator
    half = z * math.sqrt(rate * (1 - rate) / n + z * z / (4 * n * n)) / denominator
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class Settings:
    """The ``manipulation`` node, checked (see ``conf/experiment/manipulation.yaml``)."""

    tasks: tuple[str, ...]
    learners: tuple[str, ...]
    learner_params: dict[str, dict[str, Any]]
    placements: int
    placement_seed: int
    n_demos: int
    demo_seed: int
    demos: Path | None
    n_jobs: int
    video: bool
    frames: dict[str, Any]

    @classmethod
    def from_config(cls, node: Mapping[str, Any]) -> Settings:
        """From the plain ``manipulation`` node; a bad value is a one-line ConfigError."""
        if not isinstance(node, Mapping):
            raise ConfigError(f"manipulation = {node!r} should be a mapping")
        unknown = sorted(set(node) - set(DEFAULTS))
        if unknown:
            raise ConfigError(f"manipulation has no key {unknown[0]!r}; its keys: {list(DEFAULTS)}")
        values = {**DEFAULTS, **node}
        tasks = _names(values["tasks"], "tasks", list(TASK_NAMES))
        learners = _names(values["learners"], "learners", None)
        params = values["learner_params"] or {}
        if not isinstance(params, Mapping) or not all(
            isinstance(v, Mapping) for v in params.values()
        ):
            raise ConfigError(
                "manipulation.learner_params should map a learner to its parameters, e.g. "
                "{gan: {epochs: 100}}"
            )
        placements = _integer(values["placements"], "placements", 1, 100_000)
        placement_seed = _integer(values["placement_seed"], "placement_seed", 0, MAX_SEED)
        n_demos = _integer(values["n_demos"], "n_demos", 1, 1000)
        demo_seed = _integer(values["demo_seed"], "demo_seed", 0, MAX_SEED)
        overlap = set(range(demo_seed, demo_seed + n_demos)) & set(
            range(placement_seed, placement_seed + placements)
        )
        if overlap and values["demos"] is None:
            raise ConfigError(
                f"manipulation: demonstration seeds {demo_seed}.. and placement seeds "
                f"{placement_seed}.. share {min(overlap)}; the placements must be unseen "
                "(move manipulation.placement_seed)"
            )
        n_jobs = _integer(values["n_jobs"], "n_jobs", 1, 256)
        if not isinstance(values["video"], bool):
            raise ConfigError(f"manipulation.video = {values['video']!r} should be true or false")
        frames = values["frames"] or {}
        if not isinstance(frames, Mapping) or set(frames) - set(TASK_NAMES):
            raise ConfigError(
                f"manipulation.frames should map tasks {list(TASK_NAMES)} to their frames"
            )
        demos = values["demos"]
        return cls(
            tasks,
            learners,
            {str(k): dict(v) for k, v in params.items()},
            placements,
            placement_seed,
            n_demos,
            demo_seed,
            None if demos is None else Path(str(demos)),
            n_jobs,
            values["video"],
            dict(frames),
        )


def _names(value: Any, key: str, allowed: list[str] | None) -> tuple[str, ...]:
    value = [value] if isinstance(value, str) else value
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise ConfigError(f"manipulation.{key} = {value!r} should be a non-empty list of names")
    for name in value:
        if allowed is not None and name not in allowed:
            raise ConfigError(f"manipulation.{key}: unknown {name!r}; available: {allowed}")
    return tuple(dict.fromkeys(value))


def _integer(value: Any, key: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ConfigError(f"manipulation.{key} = {value!r} should be an integer in [{low}, {high}]")
    return value


def demonstrations(task: str, settings: Settings, out: Path) -> tuple[list[Any], Path]:
    """The task's demonstrations: read from ``settings.demos`` (a file, or ``<task>.hdf5`` in
    a folder), else recorded into ``out/demos/<task>.hdf5`` (and read from there when a run
    into the same dir finds it); the first ``n_demos`` successful ones. Returns them and the
    file."""
    from lfdkit.manipulation.record import main as record
    from lfdkit.manipulation.robomimic_io import read_hdf5

    given = settings.demos
    if given is not None and given.suffix.lower() in (".hdf5", ".h5"):
        path = given
    else:
        path = (given or out / "demos") / f"{task.lower()}.hdf5"
    if not path.is_file():
        if given is not None and path == given:
            raise DataError(f"manipulation.demos: {given} is not a file")
        argv = ["--task", task.lower(), "--out", str(path)]
        argv += ["--n-demos", str(settings.n_demos), "--seed", str(settings.demo_seed)]
        if record(argv) != 0:
            raise DataError(f"manipulation: no {task} demonstration succeeded; see the log above")
    episodes = [e for e in read_hdf5(path) if e.success]
    if episodes and episodes[0].task != task:
        raise DataError(f"manipulation: {path} holds {episodes[0].task} demonstrations, not {task}")
    return episodes[: settings.n_demos], path


def build_learner(name: str, settings: Settings) -> Any:
    """The learner ``name`` with its ``learner_params`` (progress bars off)."""
    from lfdkit.discovery import load_plugins
    from lfdkit.registry import LEARNERS

    load_plugins([])
    params = {"progress": False, **settings.learner_params.get(name, {})}
    return LEARNERS.build(name, params)


#: A planned trajectory: times (T,) s, positions (T, 3) m, quats (T, 4) xyzw, gripper (T,).
Plan = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def _plan(skill: Any, placement: dict[str, Any]) -> tuple[Plan, float]:
    started = time.perf_counter()
    plan = skill.plan(placement["objects"], placement["eef_pos"], placement["eef_quat"])
    return plan, time.perf_counter() - started


def placements(task: str, seeds: Sequence[int]) -> dict[int, dict[str, Any]]:
    """Each seed's object poses at reset and the grip site's pose there (what a skill is
    planned from)."""
    from lfdkit.manipulation import env as envs

    env = envs.make_env(task, seeds[0])
    found = {}
    for seed in seeds:
        envs.reset_to_seed(env, seed)
        position, quat = envs.eef_pose(env)
        found[seed] = {"objects": envs.object_poses(env), "eef_pos": position, "eef_quat": quat}
    env.close()
    return found


def run_episodes(task: str, jobs: list[tuple[str, int, Plan]]) -> list[dict]:
    """Execute ``(learner, seed, plan)`` jobs of ``task`` in one environment (a worker's
    share): each result's success, tracking numbers, wall time and arrays, or why it did not
    move (an unreachable pose)."""
    from lfdkit.manipulation import env as envs
    from lfdkit.manipulation.executor import UnreachablePoseError, execute

    env = envs.make_env(task, jobs[0][1])
    results = []
    for learner, seed, plan in jobs:
        started, cpu = time.perf_counter(), time.process_time()
        row: dict[str, Any] = {"task": task, "learner": learner, "seed": seed}
        try:
            result = execute(task, seed, *plan, env=env)
        except UnreachablePoseError as err:
            row.update(success=False, error=str(err), wall_s=time.perf_counter() - started)
            row["cpu_s"] = time.process_time() - cpu
            results.append(row)
            continue
        row.update(
            success=bool(result.success),
            error="",
            tracking_rms_mm=result.info["tracking_rms_mm"],
            angle_rms_deg=result.info["angle_rms_deg"],
            wall_s=time.perf_counter() - started,
            cpu_s=time.process_time() - cpu,
            arrays={
                "times": result.times,
                "commanded_pos": result.commanded_pos,
                "commanded_quat": result.commanded_quat,
                "executed_pos": result.executed_pos,
                "executed_quat": result.executed_quat,
                "joint_pos": result.joint_pos,
                "gripper": np.interp(result.times, plan[0] - plan[0][0], plan[3]),
            },
        )
        results.append(row)
    env.close()
    return results


def _one_thread() -> None:
    for variable in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(variable, "1")


def _execute_all(jobs: dict[str, list[tuple[str, int, Plan]]], n_jobs: int) -> list[dict]:
    """Every task's jobs, split into ``n_jobs`` shares per task, in joblib workers."""
    from joblib import Parallel, delayed, parallel_config

    shares = [
        (task, task_jobs[k::n_jobs])
        for task, task_jobs in jobs.items()
        for k in range(n_jobs)
        if task_jobs[k::n_jobs]
    ]
    _one_thread()
    if n_jobs == 1:
        return [row for task, share in shares for row in run_episodes(task, share)]
    with parallel_config(backend="loky", inner_max_num_threads=1):
        done = Parallel(n_jobs=n_jobs)(delayed(run_episodes)(task, share) for task, share in shares)
    return [row for rows in done for row in rows]


def video(task: str, seed: int, plan: Plan, path: Path) -> bool:
    """Run ``plan`` at ``seed`` once more with robosuite's ``agentview`` camera (facing the
    robot across the table) and write an animated GIF to ``path`` (with Pillow; False
    without it)."""
    try:
        from PIL import Image
    except ImportError:
        log.warning("no video of %s: Pillow is not installed", task)
        return False
    from lfdkit.manipulation import env as envs
    from lfdkit.manipulation.executor import UnreachablePoseError, execute

    env = envs.make_env(task, seed, render=True, camera="agentview", width=192, height=192)
    try:
        result = execute(task, seed, *plan, env=env, frame_every=4)
    except UnreachablePoseError:
        return False
    finally:
        env.close()
    frames = result.episode.frames
    if frames is None:
        return False
    images = [Image.fromarray(frame) for frame in frames]
    path.parent.mkdir(parents=True, exist_ok=True)
    buffer = io.BytesIO()
    images[0].save(
        buffer, format="GIF", save_all=True, append_images=images[1:], duration=200, loop=0
    )
    path.write_bytes(buffer.getvalue())
    return True


def summarise(rows: list[dict], fits: dict[tuple[str, str], dict[str, Any]]) -> list[dict]:
    """One line per task and learner: successes, n, rate, Wilson 95 % interval, unreachable
    count, fit time s and generation time ms (median)."""
    table = []
    for (task, learner), fit in fits.items():
        chosen = [r for r in rows if r["task"] == task and r["learner"] == learner]
        successes = sum(r["success"] for r in chosen)
        low, high = wilson_interval(successes, len(chosen))
        table.append(
            {
                "task": task,
                "learner": learner,
                "successes": successes,
                "n": len(chosen),
                "rate": successes / len(chosen) if chosen else float("nan"),
                "ci_low": low,
                "ci_high": high,
                "unreachable": sum(bool(r.get("error")) for r in chosen),
                "fit_s": fit["fit_s"],
                "generation_ms": fit["generation_ms"],
                "n_demos": fit["n_demos"],
            }
        )
    return table


def table_markdown(table: list[dict]) -> str:
    """The summary table as Markdown."""
    lines = [
        "| task | learner | success | rate | 95 % interval | unreachable | fit (s) | "
        "generation (ms) | demos |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in table:
        lines.append(
            f"| {row['task']} | {row['learner']} | {row['successes']}/{row['n']} | "
            f"{100 * row['rate']:.0f} % | {100 * row['ci_low']:.0f}-{100 * row['ci_high']:.0f} % "
            f"| {row['unreachable']} | {row['fit_s']:.2f} | {row['generation_ms']:.1f} | "
            f"{row['n_demos']} |"
        )
    return "\n".join(lines)


def run(cfg: Mapping[str, Any], out: Path) -> str:
    """The experiment of the plain config ``cfg`` (its ``manipulation`` node) into ``out``;
    returns the line the run ends with."""
    from lfdkit.manipulation.skill import DEFAULT_FRAMES, TaskFrames, fit_skill
    from lfdkit.report import save_npz_atomic, write_json_atomic

    settings = Settings.from_config(cfg.get("manipulation") or {})
    started = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    tasks = [TASK_NAMES[t] for t in settings.tasks]
    if settings.demos is not None and settings.demos.suffix.lower() in (".hdf5", ".h5"):
        from lfdkit.manipulation.robomimic_io import read_hdf5

        tasks = [read_hdf5(settings.demos)[0].task]  # a file: its own task alone
    seeds = list(range(settings.placement_seed, settings.placement_seed + settings.placements))
    # every task's frames checked before any demonstration is recorded
    task_frames = {}
    for task in tasks:
        node = settings.frames.get(task.lower())
        task_frames[task] = (
            DEFAULT_FRAMES[task] if node is None else TaskFrames.from_config(node, task)
        )
    fits: dict[tuple[str, str], dict[str, Any]] = {}
    jobs: dict[str, list[tuple[str, int, Plan]]] = {}
    first_plans: dict[str, Plan] = {}
    sources = {}
    for task in tasks:
        episodes, path = demonstrations(task, settings, out)
        sources[task] = str(path)
        frames = task_frames[task]
        scenes = placements(task, seeds)
        jobs[task] = []
        for learner_name in settings.learners:
            skill = fit_skill(task, episodes, build_learner(learner_name, settings), frames)
            generation = []
            for seed in seeds:
                plan, elapsed = _plan(skill, scenes[seed])
                generation.append(elapsed)
                jobs[task].append((learner_name, seed, plan))
                first_plans.setdefault(task, plan)
            fits[(task, learner_name)] = {
                "fit_s": skill.info["fit_s"],
                "generation_ms": 1000 * float(np.median(generation)),
                "n_demos": len(skill.info["used"]),
                "left_out": skill.info["left_out"],
            }
            log.info(
                "%s %s: fit on %d demonstrations in %.2f s",
                task,
                learner_name,
                len(skill.info["used"]),
                skill.info["fit_s"],
            )
    fitted_s = time.perf_counter() - started
    rows = _execute_all(jobs, settings.n_jobs)
    rows.sort(
        key=lambda r: (tasks.index(r["task"]), settings.learners.index(r["learner"]), r["seed"])
    )
    executed_s = time.perf_counter() - started - fitted_s
    videos = {}
    if settings.video:
        for task, plan in first_plans.items():
            path = out / "videos" / f"{task.lower()}.gif"
            if video(task, settings.placement_seed, plan, path):
                videos[task] = str(path.relative_to(out))
    table = summarise(rows, fits)
    wall_s = time.perf_counter() - started
    cpu_s = float(sum(r["cpu_s"] for r in rows))
    arrays = {
        f"{r['task']}/{r['learner']}/{r['seed']}/{name}": value
        for r in rows
        for name, value in r.get("arrays", {}).items()
    }
    save_npz_atomic(out / "trajectories.npz", arrays)
    _write_episodes(out / "episodes.csv", rows)
    _write_table_csv(out / "summary.csv", table)
    markdown = table_markdown(table)
    notes = (
        f"\n\n{len(seeds)} placements per task (env seeds {seeds[0]}-{seeds[-1]}), "
        f"{settings.n_jobs} joblib workers; wall time {wall_s:.0f} s (fitting and planning "
        f"{fitted_s:.0f} s, executing {executed_s:.0f} s, the episodes' own CPU time "
        f"{cpu_s:.0f} s). Success: robosuite's env._check_success() after the trajectory. "
        "Interval: Wilson score, 95 %.\n"
    )
    unreachable = [
        f"- {r['task']} {r['learner']} seed {r['seed']}: {r['error']}"
        for r in rows
        if r.get("error")
    ]
    if unreachable:
        notes += "\nNot executed (a pose out of reach):\n\n" + "\n".join(unreachable) + "\n"

    write_text(
        out / "summary.md", "# Manipulation: success per task and learner\n\n" + markdown + notes
    )
    write_json_atomic(
        out / "metrics.json",
        {
            "status": "complete",
            "manipulation": {
                "table": table,
                "demos": sources,
                "left_out": {f"{t}/{n}": f["left_out"] for (t, n), f in fits.items()},
                "videos": videos,
                "wall_s": wall_s,
                "fit_and_plan_s": fitted_s,
                "execute_s": executed_s,
                "episodes_cpu_s": cpu_s,
                "settings": dict(cfg.get("manipulation") or {}),
            },
        },
    )
    print(markdown, flush=True)
    return f"{len(rows)} episodes in {wall_s:.0f} s; summary.md"


def _write_episodes(path: Path, rows: list[dict]) -> None:
    keys = ["task", "learner", "seed", "success", "tracking_rms_mm", "angle_rms_deg", "wall_s"]
    keys.append("cpu_s")
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow([*keys, "error"])
    for row in rows:
        writer.writerow([*(row.get(k, "") for k in keys), row.get("error", "")])
    write_text(path, buffer.getvalue())


def _write_table_csv(path: Path, table: list[dict]) -> None:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(table[0]) if table else ["task"])
    writer.writeheader()
    writer.writerows(table)
    write_text(path, buffer.getvalue())

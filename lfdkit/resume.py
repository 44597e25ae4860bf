"""Finding the interrupted training that ``checkpoint.resume=true`` continues.

A run is resumable when it has a training checkpoint (``checkpoint/last.pt``), did not finish,
was not already resumed by a finished run, and its config matches the resuming run's in every
group that decides what is trained (:data:`RESUME_MUST_MATCH`), learner settings that only say
how long or how verbosely to train (:func:`may_change`) excepted.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from lfdkit.errors import ConfigError
from lfdkit.reading import read_json, read_yaml
from lfdkit.rundir import CONFIG_FILE, METRICS_FILE, TRAINING_CHECKPOINT

#: The learner keys that may differ between an interrupted run and the run that resumes it:
#: those a run dir written before ``checkpoint:`` held them has in its learner node; beside
#: them, the learner's fields marked ``param(..., resumable=True)`` (:func:`may_change`).
RESUME_MAY_CHANGE = ("resume", "checkpoint")
#: The config groups that must match for ``checkpoint.resume=true`` to pick a run.
RESUME_MUST_MATCH = ("dataset", "preprocess", "representation", "split", "seed", "learner")


def may_change(learner: object) -> tuple[str, ...]:
    """The learner keys that may change on resume: :data:`RESUME_MAY_CHANGE` and the fields of
    the learner ``learner``'s config (by registered name) marked resumable."""
    from lfdkit.registry import LEARNERS, config_of
    from lfdkit.schema import resumable_fields

    if not isinstance(learner, str) or learner not in LEARNERS:
        return RESUME_MAY_CHANGE
    return RESUME_MAY_CHANGE + resumable_fields(config_of(LEARNERS.get(learner)))


def resume_signature(cfg: dict[str, Any]) -> dict[str, Any]:
    """What of a run config must match for its training to be resumed by another."""
    signature = {key: cfg.get(key) for key in RESUME_MUST_MATCH}
    learner = dict(signature["learner"] or {})
    for key in may_change(learner.get("name")):
        learner.pop(key, None)
    signature["learner"] = learner
    return signature


def find_resumable(cfg: dict[str, Any], root: Path, exclude: Path | None = None) -> Path:
    """The newest run dir under ``root`` that was interrupted or killed with a training
    checkpoint and whose config matches ``cfg`` (:func:`resume_signature`); ``exclude`` (the
    resuming run's own dir) and runs that a finished run under ``root`` already resumed are
    not picked. ConfigError when there is none."""
    from lfdkit import report

    mine = resume_signature(cfg)
    resumed = set()
    for metrics_file in root.glob(f"**/{METRICS_FILE}"):
        try:
            metrics = read_json(metrics_file)
            source = metrics["learner"]["resumed"]["from"]
        except (OSError, ValueError, KeyError, TypeError):
            continue
        if metrics.get("status") == report.COMPLETE:
            resumed.add(Path(source).resolve())
    found, other = [], 0
    for checkpoint in root.glob(f"**/{TRAINING_CHECKPOINT}"):
        run_dir = checkpoint.parent.parent
        if run_dir == exclude or report.status(run_dir) == report.COMPLETE:
            continue
        if checkpoint.resolve() in resumed:
            continue
        try:
            theirs = read_yaml(run_dir / CONFIG_FILE)
        except (OSError, ValueError):
            continue
        if isinstance(theirs, dict) and resume_signature(theirs) == mine:
            found.append((checkpoint.stat().st_mtime, run_dir))
        else:
            other += 1
    if not found:
        extra = f" ({other} interrupted run(s) of other configs)" if other else ""
        raise ConfigError(
            f"checkpoint.resume=true found no interrupted run of this config under {root}"
            f"{extra}; give one: checkpoint.resume=RUN_DIR"
        )
    return max(found)[1]

"""The report a run leaves in its output directory.

* ``metrics.json``: nested metrics (``reproduction.mse``, ``generation_ms``, ...). Written last:
  a directory without it is not a finished report.
* ``trajectories.npz``: ``demos`` ``(n_demos, n_points, n_dims)``, ``generated``
  ``(n_points, n_dims)`` and, when those stages ran, ``generalised``, ``commanded`` and
  ``executed``; all in the dataset's own units after inverse transforms (robot paths in metres).
* ``figures/*.png``: demonstrations with the learned trajectory; for 3D input the raw points,
  clipped outliers and fitted plane; the generalised trajectory; the robot's paths.
* ``config.yaml``, ``preprocess_state.npz`` and ``learner/``: what
  :meth:`lfdkit.Pipeline.from_run_dir` needs to generate again without the data.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from lfdkit.pipeline import Pipeline, RunResult

METRICS_FILE = "metrics.json"
TRAJECTORIES_FILE = "trajectories.npz"


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def write_json_atomic(path: Path, data: Any) -> None:
    """Write ``data`` as JSON to ``path`` through a temporary file and a rename."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(_jsonable(data), indent=2, sort_keys=False))
    os.replace(tmp, path)


def save_npz_atomic(path: Path, arrays: dict[str, np.ndarray]) -> None:
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.npz")
    np.savez(tmp, **arrays)
    os.replace(tmp, path)


def flatten(metrics: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}}`` -> ``{"a.b": 1}``."""
    flat: dict[str, Any] = {}
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten(value, f"{name}."))
        else:
            flat[name] = value
    return flat


def write(pipeline: Pipeline, result: RunResult) -> None:
    """Write every report file of ``result`` into ``result.output_dir``."""
    import yaml

    if result.output_dir is None:
        raise ValueError("report.write needs a result with an output_dir")
    out = Path(result.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / METRICS_FILE).unlink(missing_ok=True)  # a rerun into the same dir is unfinished
    learner_dir = out / "learner"
    staging = out / ".learner.tmp"
    shutil.rmtree(staging, ignore_errors=True)
    pipeline.model.save(staging)
    shutil.rmtree(learner_dir, ignore_errors=True)
    os.replace(staging, learner_dir)
    pipeline.chain.save(out / "preprocess_state.npz")
    (out / "config.yaml").write_text(yaml.safe_dump(pipeline.cfg, sort_keys=False))
    save_npz_atomic(out / TRAJECTORIES_FILE, result.trajectories)
    if (pipeline.cfg.get("report") or {}).get("figures", True):
        from lfdkit import plotting

        result.metrics["figures"] = plotting.draw_all(pipeline, result, out / "figures")
    write_json_atomic(out / METRICS_FILE, result.metrics)


def read(run_dir: Path | str) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """``(metrics, trajectories)`` of a finished run directory."""
    run_dir = Path(run_dir)
    metrics = json.loads((run_dir / METRICS_FILE).read_text())
    with np.load(run_dir / TRAJECTORIES_FILE, allow_pickle=False) as archive:
        trajectories = dict(archive)
    return metrics, trajectories

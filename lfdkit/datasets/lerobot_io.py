"""Demonstrations from a LeRobot dataset folder (read only; LeRobot itself is not needed).

The layout (LeRobot's v2 format)::

    meta/info.json                       codebase_version, fps, features (name -> dtype,
                                         shape, names), data_path, total_episodes, ...
    data/chunk-000/episode_000000.parquet  one row per frame: observation.state (a list of
                                         floats), timestamp (s), frame_index, episode_index,
                                         index, task_index, action, ...

Every ``data/**/*.parquet`` file is read, and its rows grouped by ``episode_index`` (so v3's
files of several episodes each are read too): one demonstration per episode, whose positions
are ``observation.state`` (or the coordinates ``columns`` of it) in frame order and whose
times are ``timestamp``. Reading parquet needs pyarrow (``lfdkit[robotdata]``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lfdkit.errors import DataError, one_line

STATE = "observation.state"
COLUMNS = (STATE, "timestamp", "episode_index", "frame_index")
EXTRA_HINT = "pip install lfdkit[robotdata]"


@dataclass(frozen=True)
class Episode:
    """One episode: ``positions`` ``(n_frames, n_dims)``, ``times`` ``(n_frames,)`` in s, and
    the parquet file it is in (``source``: ``<file>:episode_<index>``)."""

    file: Path
    index: int
    positions: np.ndarray
    times: np.ndarray

    @property
    def source(self) -> str:
        return f"{self.file}:episode_{self.index}"


def is_lerobot(folder: Path) -> bool:
    """Whether ``folder`` is a LeRobot dataset (it holds ``meta/info.json``)."""
    return (folder / "meta" / "info.json").is_file()


def _features(folder: Path) -> dict[str, Any]:
    info = folder / "meta" / "info.json"
    try:
        features = json.loads(info.read_text(encoding="utf-8")).get("features", {})
    except (OSError, UnicodeDecodeError, ValueError, AttributeError) as err:
        raise DataError(
            f"{info} is not a LeRobot info.json ({one_line(err)}); it must be a JSON object "
            "with 'features' and 'fps'"
        ) from err
    if STATE not in features:
        raise DataError(
            f"{info} has no feature {STATE!r} (it has {sorted(features)}); lfdkit reads the "
            "robot's state as the demonstration"
        )
    return dict(features)


def _table(file: Path) -> Any:
    try:
        import pyarrow.parquet as pq
    except ImportError as err:
        raise DataError(
            f"reading the LeRobot episode file {file} needs pyarrow: {EXTRA_HINT}"
        ) from err
    try:
        names = pq.read_schema(file).names
    except (OSError, ValueError, ArithmeticError) as err:
        raise _unreadable(file, err) from err
    missing = [name for name in COLUMNS if name not in names]
    if missing:
        raise DataError(
            f"{file} has no column(s) {missing} (it has {names}); a LeRobot episode file "
            f"needs {list(COLUMNS)}"
        )
    try:
        return pq.read_table(file, columns=list(COLUMNS))
    except (OSError, ValueError, ArithmeticError) as err:
        raise _unreadable(file, err) from err


def _unreadable(file: Path, err: Exception) -> DataError:
    return DataError(
        f"{file} cannot be read as parquet ({one_line(err)}): it is truncated or corrupt; "
        "copy it again"
    )


def _state(file: Path, table: Any) -> np.ndarray:
    """``observation.state`` as ``(n_rows, n_dims)`` floats."""
    rows = table.column(STATE).to_pylist()
    widths = {len(row) if isinstance(row, list) else -1 for row in rows}
    if -1 in widths or len(widths) > 1:
        raise DataError(
            f"{file}: column {STATE!r} must hold one list of numbers of the same length per "
            "row (the dataset's state vector)"
        )
    try:
        return np.array(rows, dtype=float).reshape(len(rows), -1)
    except (TypeError, ValueError) as err:
        raise DataError(f"{file}: column {STATE!r} holds values that are not numbers") from err


def _select(file: Path, state: np.ndarray, columns: list[int] | None) -> np.ndarray:
    if columns is None:
        return state
    beyond = [column for column in columns if column >= state.shape[1]]
    if beyond:
        raise DataError(
            f"{file}: dataset.columns {beyond} are beyond its {STATE} of "
            f"{state.shape[1]} coordinates (0 to {state.shape[1] - 1})"
        )
    return state[:, columns]


def _episodes(file: Path, columns: list[int] | None) -> list[Episode]:
    table = _table(file)
    state = _select(file, _state(file, table), columns)
    times = np.asarray(table.column("timestamp").to_numpy(), dtype=float)
    episode = np.asarray(table.column("episode_index").to_numpy())
    frame = np.asarray(table.column("frame_index").to_numpy())
    episodes = []
    for index in np.unique(episode):
        rows = np.flatnonzero(episode == index)
        rows = rows[np.argsort(frame[rows], kind="stable")]
        episodes.append(Episode(file, int(index), state[rows], times[rows]))
    return episodes


def read_lerobot(folder: Path, columns: list[int] | None = None) -> list[Episode]:
    """Every episode of the LeRobot dataset ``folder`` (module docstring), in file and
    episode order; ``columns`` are the indices of ``observation.state`` to keep (default:
    all). Raises one :class:`~lfdkit.errors.DataError` naming the file it cannot use."""
    _features(folder)
    files = sorted((folder / "data").glob("**/*.parquet"))
    if not files:
        raise DataError(
            f"{folder} is a LeRobot dataset (meta/info.json) without episode files; expected "
            "data/chunk-000/episode_000000.parquet, ..."
        )
    return [episode for file in files for episode in _episodes(file, columns)]

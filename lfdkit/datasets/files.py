"""A folder of the user's own demonstrations.

Formats (one demonstration per file; files sorted by name):

* ``.csv``: a header row naming the columns, then one row per sample. Columns ``x``, ``y``
  and optionally ``z`` are positions; an optional ``t`` (or ``time``) column gives seconds.
  Without ``t`` the samples are spaced ``1 / rate_hz`` apart.
* ``.npy``: an ``(n_points, n_dims)`` array of positions, spaced ``1 / rate_hz`` apart.
* ``.npz``: arrays ``positions`` ``(n_points, n_dims)``, optional ``times`` ``(n_points,)``
  and an optional string ``label``.

The label is the ``.npz`` ``label`` if present, else the name of the sub-folder the file is in,
else the file name up to its last ``_`` (``A_03.csv`` -> ``A``), else the ``label`` option.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from lfdkit.datasets.base import Dataset
from lfdkit.errors import ConfigError, DataError
from lfdkit.registry import DATASETS
from lfdkit.types import Demonstration, DemoSet

SUFFIXES = (".csv", ".npy", ".npz")
TIME_COLUMNS = ("t", "time", "times")
POSITION_COLUMNS = ("x", "y", "z")


def _read_csv(path: Path, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    with path.open(newline="") as handle:
        rows = [row for row in csv.reader(handle) if row and any(cell.strip() for cell in row)]
    if len(rows) < 3:
        raise DataError(f"{path}: needs a header row and at least 2 samples")
    header = [cell.strip().lower() for cell in rows[0]]
    columns = [name for name in POSITION_COLUMNS if name in header]
    if not columns or columns != list(POSITION_COLUMNS[: len(columns)]):
        raise DataError(
            f"{path}: header {rows[0]} must name position columns x, y (and z); "
            "an optional t column gives seconds"
        )
    try:
        values = np.array([[float(cell) for cell in row] for row in rows[1:]])
    except ValueError as err:
        raise DataError(
            f"{path}: non-numeric value ({err}); only the first row may be a header"
        ) from err
    if values.shape[1] != len(header):
        raise DataError(f"{path}: rows have {values.shape[1]} values for {len(header)} columns")
    positions = values[:, [header.index(c) for c in columns]]
    time_column = next((c for c in TIME_COLUMNS if c in header), None)
    if time_column is None:
        return positions, np.arange(len(positions)) / rate_hz
    return positions, values[:, header.index(time_column)]


def _label_from_name(path: Path, root: Path) -> str | None:
    if path.parent != root:
        return path.parent.name
    stem, sep, _ = path.stem.rpartition("_")
    return stem if sep else None


@DATASETS.register("files")
class FilesDataset(Dataset):
    """Demonstrations read from ``path`` (see the module docstring for the formats).

    Args:
        path: the folder (searched recursively).
        units: unit of the positions, carried into the report.
        rate_hz: sample rate for files without time stamps.
        label: label of files that give none.
    """

    def __init__(
        self, path: str = "", units: str = "unit", rate_hz: float = 100.0, label: str | None = None
    ) -> None:
        if not path:
            raise ConfigError("dataset 'files' needs dataset.path=FOLDER")
        if rate_hz <= 0:
            raise ConfigError(f"dataset 'files': rate_hz must be > 0, got {rate_hz}")
        self.path, self.units, self.rate_hz, self.label = (
            Path(path).expanduser(),
            units,
            rate_hz,
            label,
        )

    def load(self) -> DemoSet:
        root = self.path
        if not root.is_dir():
            raise DataError(f"dataset 'files': folder {root} does not exist")
        files = sorted(p for p in root.rglob("*") if p.suffix.lower() in SUFFIXES and p.is_file())
        if not files:
            raise DataError(
                f"dataset 'files': no .csv, .npy or .npz files in {root}; see the README for the "
                "format"
            )
        demos = [self._read(path, root) for path in files]
        return DemoSet(tuple(demos), root.name, {"dataset": "files", "path": str(root)})

    def _read(self, path: Path, root: Path) -> Demonstration:
        label = _label_from_name(path, root) or self.label
        try:
            if path.suffix.lower() == ".csv":
                positions, times = _read_csv(path, self.rate_hz)
            elif path.suffix.lower() == ".npy":
                positions = np.load(path, allow_pickle=False)
                times = np.arange(len(positions)) / self.rate_hz
            else:
                with np.load(path, allow_pickle=False) as archive:
                    if "positions" not in archive:
                        raise DataError(f"{path}: an .npz needs an array named 'positions'")
                    positions = archive["positions"]
                    times = (
                        archive["times"]
                        if "times" in archive
                        else np.arange(len(positions)) / self.rate_hz
                    )
                    if "label" in archive:
                        label = str(archive["label"])
        except DataError:
            raise
        except (OSError, ValueError) as err:
            raise DataError(f"{path}: cannot be read ({type(err).__name__}: {err})") from err
        return Demonstration(positions, times, label, self.units, source=str(path))

"""The layout of a run's output directory: every file name a run writes or reads back.

The CLI, the pipeline, the report, the summaries and the learners import these names, so the
layout is defined here and nowhere else::

    <run dir>/
      config.yaml             the composed config (what Pipeline.from_run_dir rebuilds from)
      metrics.json            written last: a folder without it is not a finished run
      trajectories.npz        demonstrations, references, generated and executed trajectories
      preprocess_state.npz    the fitted filter chain (to map new trajectories back)
      learner/                the learner's checkpoint folder
      checkpoint/last.pt      the GAN's training checkpoint (to resume an interrupted training)
      figures/                overview.png, learned.png, ...
      export/                 what lfdkit export wrote (cartesian.csv, joints.csv, trajectory.json)
      error.txt               the one-line error of a run that stopped on bad input
"""

from __future__ import annotations

from pathlib import Path

CONFIG_FILE = "config.yaml"
METRICS_FILE = "metrics.json"
TRAJECTORIES_FILE = "trajectories.npz"
PREPROCESS_STATE = "preprocess_state.npz"
LEARNER_DIR = "learner"
#: The training checkpoint, relative to the run dir.
TRAINING_CHECKPOINT = Path("checkpoint") / "last.pt"
FIGURES_DIR = "figures"
#: Where ``lfdkit export RUN_DIR`` writes by default.
EXPORT_DIR = "export"
ERROR_FILE = "error.txt"
#: Where Hydra keeps a job's composed config and overrides inside its run dir.
HYDRA_DIR = ".hydra"


def outputs_root() -> Path:
    """The folder every run and multirun dir goes under: ``outputs/`` in the working
    directory (``hydra.run.dir`` and ``hydra.sweep.dir`` in ``conf/config.yaml``)."""
    return Path.cwd() / "outputs"


def names_a_folder(word: str) -> bool:
    """Whether the command-line ``word`` names a run dir rather than a ``KEY=VALUE`` or a
    flag: no ``=`` in it, or a folder that exists (a multirun's job folder may be named
    ``dataset.shape=A``)."""
    return not word.startswith("-") and ("=" not in word or Path(word).is_dir())

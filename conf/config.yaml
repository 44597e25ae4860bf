# lfdkit's main config. Each group below is one pipeline stage; `lfdkit GROUP=OPTION` swaps it
# and `lfdkit GROUP.KEY=VALUE` changes one of its parameters. `lfdkit plugins` lists the options.
defaults:
  - dataset: handwriting
  - preprocess: planar
  - representation: bezier
  - learner: mean
  - generaliser: none
  - robot: none
  # _self_ before experiment: an experiment preset may override top-level keys (split, metrics).
  - _self_
  - experiment: none
  # Names the failed jobs of a multirun and ends it with exit code 2 (lfdkit/experiments/launchers.py).
  - override hydra/callbacks: failed_jobs

# Random seed of augmentation and learning.
seed: 0
# Class to generate and evaluate (null: the dataset's first label).
label: null
split:
  # Demonstrations per class held out for evaluation (the last ones); 0 evaluates on the
  # training demonstrations.
  n_test: 0
# Metrics of the learned trajectory against each reference demonstration.
metrics: [mse, rmse, dtw, frechet, dca, jerk, start_error, goal_error]
# Calls of generate() timed for `generation_ms` (the median is reported).
timing_repeats: 20
# Metric a sweeper minimises: a dotted path into metrics.json (reproduction.dtw); null: none.
objective: null
# Extra plugin modules or .py files to import before the run is built (relative paths: the
# working directory, then the project root).
plugins: []
report:
  figures: true

# Run dirs: time stamp plus a random run id (lfdkit.run_id), so that runs and multiruns started in
# the same second never share a directory.
hydra:
  run:
    dir: ${hydra.runtime.cwd}/outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}-${lfdkit.run_id:}
  sweep:
    dir: ${hydra.runtime.cwd}/outputs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}-${lfdkit.run_id:}
    subdir: ${hydra.job.num}
  job:
    name: lfdkit
    chdir: false
  help:
    app_name: lfdkit
    header: |
      lfdkit: learning from demonstration composed from plugins.
      Run the pipeline with Hydra overrides (lfdkit learner=gan dataset.shape=A),
      sweep with -m. Sub-commands: 'lfdkit plugins' lists every registered plugin,
      'lfdkit summary DIR' rebuilds an experiment summary, 'lfdkit record' records
      demonstrations on the simulated UR5e.

# lfdkit's main config. Each group below is one pipeline stage; `lfdkit GROUP=OPTION` swaps it
# and `lfdkit GROUP.KEY=VALUE` changes one of its parameters. `lfdkit plugins` lists the options.
#
# The default run is the paper's pipeline on built-in data: the handwritten '7' recorded in 3D
# with sensor noise and spikes -> MAD clipping -> SVD plane -> Bezier -> GAN -> affine map to a
# new start and goal -> drawn by the simulated UR5e (the kinematic robot without the sim extra).
# `lfdkit experiment=quick` is the 2D mean-learner run of a few seconds.
#
# Where the defaults come from: a plugin's options (learner=gan, robot=ur5e, ...) are made from
# its config dataclass, the one place its defaults are written, and stored in Hydra's
# ConfigStore (lfdkit.config.store_plugin_options); `lfdkit plugins NAME` prints every
# parameter with its default and meaning, and `lfdkit --cfg job` the composed config. The
# files in conf/<group>/ are presets naming only what differs (learner=gan_paper,
# generaliser=affine_kept, dataset=handwriting_3d), preprocessing chains and experiments.
defaults:
  - dataset: handwriting_3d
  - preprocess: auto
  - representation: bezier
  - learner: gan
  - generaliser: affine
  - robot: auto
  # Where the run's numbers go besides its report: csv (its own files), tensorboard, mlflow.
  - logger: csv
  # _self_ before experiment: an experiment preset may override top-level keys (split, metrics).
  - _self_
  - experiment: null
  # Presets that check a setup (conf/debug/): debug=fast (seconds, every stage), debug=overfit.
  - debug: null
  # Names the failed jobs of a multirun and ends it with exit code 2; writes summary.md/csv
  # into every multirun's sweep dir (lfdkit/experiments/).
  - override hydra/callbacks: lfdkit

# Random seed of augmentation and learning.
seed: 0
# Class to generate and evaluate (null: the dataset's first label).
label: null
split:
  # Demonstrations per class held out for evaluation (the last ones); 0 evaluates on the
  # training demonstrations.
  n_test: 0
# Where the generaliser takes the learned trajectory (dataset units; lfdkit/task.py).
task:
  # New start and goal, [x, y] or [x, y, z]; null: derived from the demonstrations' mean
  # start-goal chord, turned by turn_deg about its middle (in the demonstrations' plane),
  # stretched by `stretch` and moved by `shift` = [along, across] chord lengths.
  start: null
  goal: null
  # Points [[x, y], ...] the trajectory must pass through, in order.
  via_points: []
  turn_deg: 30.0
  stretch: 1.5
  shift: [0.3, -0.3]
  # Orientations [x, y, z, w] at the start and at the goal (both or neither), for data that
  # carry orientations; null: orientations turn with the positions' map (docs/channels.md).
  start_orientation: null
  goal_orientation: null
# Metrics of the learned trajectory against each reference demonstration.
metrics: [mse, rmse, dtw, frechet, dca, jerk, start_error, goal_error]
# Calls of generate() timed for `generation_ms` (the median is reported).
timing_repeats: 20
# Metric a sweeper minimises: a dotted path into metrics.json (reproduction.dtw); null: none.
objective: null
# The study a run belongs to (an experiment preset names its own): its run and sweep dirs go
# under outputs/<study>/ and outputs/multirun/<study>/; null: straight under them.
study: null
# Extra plugin modules or .py files to import before the run is built (relative paths: the
# working directory, then the project root).
plugins: []
report:
  # Figures in figures/: true (all), false, overview (overview.png only) or auto: all in a
  # single run, overview.png only in each job of a multirun (its summary draws the study).
  figures: auto
# Print the composed config as a tree before the run starts (rich's, when it is installed).
print_config: false
# A saved model instead of training, or an interrupted training continued (set one at most).
checkpoint:
  # A finished run's learner/ folder (or its run dir) loaded instead of training.
  load: null
  # Continue an interrupted training: true (the newest interrupted run of this same config
  # under outputs/), or a run dir / checkpoint .pt file. The resumed run writes its own new
  # run dir.
  resume: false

# Run dirs (defined here only): the study, a time stamp and a random run id (lfdkit.run_id), so
# that runs and multiruns started in the same second never share a directory.
hydra:
  run:
    dir: ${hydra.runtime.cwd}/outputs/${lfdkit.under:${study}}${now:%Y-%m-%d}/${now:%H-%M-%S}-${lfdkit.run_id:}
  sweep:
    dir: ${hydra.runtime.cwd}/outputs/multirun/${lfdkit.under:${study}}${now:%Y-%m-%d}/${now:%H-%M-%S}-${lfdkit.run_id:}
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
      demonstrations on the simulated UR5e, 'lfdkit show RUN_DIR' summarises a run,
      'lfdkit eval RUN_DIR dataset=...' scores its learner on other data.

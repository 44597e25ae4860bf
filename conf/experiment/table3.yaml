# @package _global_
# Table 3 of the paper: letters 'A', 'G' and 'X' recorded on the simulated UR5e, cleaned (MAD,
# SVD plane), learned, generalised to a new start and goal on the writing board and drawn by the
# UR5e again. DCA and Procrustes shape error of the executed path against the demonstrations
# (both resampled by arc length), the GAN's trajectory generalised by the affine map (scaled:
# lfdkit's default similarity; kept: eq. 21 as the paper writes it) and by a DMP. First record
# the demonstrations, then run the sweep from the same folder:
#   lfdkit record recordings/ur5e
#   lfdkit -m experiment=table3        (summary.md/csv and summary_grid.png in the sweep dir)
defaults:
  - override /dataset: files
  - override /preprocess: robot3d
  - override /learner: gan
  - override /generaliser: affine
  - override /robot: ur5e

dataset:
  path: recordings/ur5e
  units: mm
split:
  n_test: 0
metrics: [mse, dca]

# The recordings are world positions in mm (lfdkit record's default board: origin
# [0, 0, 900] mm, tilted by [20, -15, 90] degrees), so the robot draws in the world frame.
robot:
  origin: [0.0, 0.0, 0.0]
  orientation_deg: [0.0, 0.0, 0.0]
  scale: 0.001
  # world coordinates: never moved or shrunk to fit (an unreachable point is an error)
  placement: fixed

# Two tasks per letter on the board (world mm): the demonstrations' start moved by (45, -35) mm
# in the board's axes, and their start-goal chord turned by 25 degrees and made 1.4 times
# longer (mild), or turned by 90 degrees and made 1.5 times longer (turned).
variant: mild
tasks:
  A:
    mild: {start: [32.9, 46.6, 900.1], goal: [8.2, 44.9, 909.0]}
    turned: {start: [32.9, 46.6, 900.1], goal: [21.0, 21.1, 897.7]}
  G:
    mild: {start: [2.8, 76.6, 919.5], goal: [26.2, 72.1, 909.4]}
    turned: {start: [2.8, 76.6, 919.5], goal: [19.7, 98.5, 918.9]}
  X:
    mild: {start: [32.9, 46.6, 900.1], goal: [10.6, 93.5, 921.0]}
    turned: {start: [32.9, 46.6, 900.1], goal: [-23.5, 41.3, 919.9]}
task:
  start: ${tasks.${label}.${variant}.start}
  goal: ${tasks.${label}.${variant}.goal}

summary:
  title: "Table 3: letters recorded on the UR5e, generalised and executed"
  # off_chord labels the affine rows (kept: the paper; scaled: a similarity map), as in table2.
  rows: [generaliser.name, generaliser.off_chord]
  order: [affine scaled, affine kept, dmp]
  columns: label
  metrics:
    DCA: robot.demo_dca
    Procrustes: robot.demo_procrustes
    Tracking RMS (mm): robot.tracking_rms_mm
  panels: [label, variant]

study: table3

hydra:
  sweeper:
    params:
      generaliser: affine,affine_kept,dmp
      label: A,G,X
      variant: mild,turned

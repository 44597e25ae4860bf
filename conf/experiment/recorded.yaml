# @package _global_
# Your own recordings in world coordinates (what `lfdkit record` writes: positions in mm in the
# world frame), learned and drawn by the simulated UR5e in that same frame, with the paper's
# 3D cleaning. One preset instead of the dataset, preprocessing, units and robot-frame overrides:
#   lfdkit record recordings/ur5e
#   lfdkit experiment=recorded label=G
#   lfdkit experiment=recorded dataset.path=my_recordings label=A learner=mean
# (`robot.scale` is metres per dataset unit: add robot.scale=1 for recordings in metres.)
# The task is derived from the demonstrations (task.turn_deg, stretch, shift) unless
# task.start / task.goal are given, in the recordings' units.
defaults:
  - override /dataset: files
  - override /preprocess: robot3d
  - override /generaliser: affine
  - override /robot: ur5e

dataset:
  path: recordings/ur5e
  units: mm
# World positions: the robot draws them one to one (its frame is the world's, in metres).
robot:
  origin: [0.0, 0.0, 0.0]
  orientation_deg: [0.0, 0.0, 0.0]
  scale: 0.001
  # world coordinates: never moved or shrunk to fit (an unreachable point is an error)
  placement: fixed

# @package _global_
# The GAN learner in a few seconds on the 2D handwriting (no generaliser, no robot): fewer
# samples and steps, for tests and quick looks. Quality is not the point: use learner=gan for
# results.
#   lfdkit experiment=gan_fast
defaults:
  - override /dataset: handwriting
  - override /preprocess: planar
  - override /learner: gan
  - override /generaliser: none
  - override /robot: none

learner:
  n_points: 16
  width: 128
  epochs: 20
  steps_per_epoch: 2
  batch_size: 32
  # All 20 epochs: other tests resume and extend this run by its epoch count.
  min_epochs: 20
  patience: 5
  progress: false

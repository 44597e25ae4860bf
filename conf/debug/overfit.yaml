# @package _global_
# Can the GAN learn at all? One 2D demonstration, learned as it is (no augmentation), by a
# generator without latent input trained for all 150 epochs (no early stop): its trajectory
# should end within 2 % of the demonstration (metrics.json reproduction.rmse, in the
# demonstration's mm, against its 40 mm height). A setup that cannot overfit one example will
# not learn seven.
#   lfdkit debug=overfit
defaults:
  - override /dataset: handwriting
  - override /preprocess: planar
  - override /representation: raw
  - override /learner: gan
  - override /generaliser: none
  - override /robot: none

dataset:
  n_demos: 1
learner:
  latent_dim: 0
  pairing: random
  width: 256
  epochs: 150
  min_epochs: 150
  batch_size: 8
  checkpoint_every: 0
  progress: false
timing_repeats: 1
report:
  figures: false

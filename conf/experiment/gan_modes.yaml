# @package _global_
# A class drawn along several paths (modes), learnt by the GAN with a mixture latent (one of
# latent_dim codes; the default Gaussian's connected mass leaves samples between the paths) and
# cover pairing against 8 draws (as it was measured): samples on every path and none between
# them (docs/gan.md).
# generate() returns one of the paths (learner.estimate: mode; the default, mean, would average
# them into a path nobody drew); Learner.sample(label, n) draws distinct trajectories on all.
# This preset picks the data and the estimate and skips generalisation and the robot.
#   lfdkit experiment=gan_modes            (the handwriting 'A' begun at either foot)
#   lfdkit experiment=gan_modes dataset=lasa dataset.shape=Multi_Models_1
defaults:
  - override /dataset: handwriting
  - override /preprocess: planar
  - override /learner: gan
  - override /generaliser: none
  - override /robot: none

dataset:
  shape: A_two_styles
learner:
  latent: mixture
  latent_draws: 8
  estimate: mode

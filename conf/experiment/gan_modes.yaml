# @package _global_
# The GAN for classes drawn along several paths (modes): latent codes from a mixture, each
# demonstration paired with its nearest sample and each sample with its nearest demonstration
# (README, "The GAN learner": several modes). generate() gives the expected trajectory (the
# paths' average), Learner.sample(label, n) distinct trajectories on the paths.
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
representation:
  # Mixing two demonstrations' control points would draw between the paths.
  mix: false
learner:
  latent_dim: 8
  latent: mixture
  pairing: nearest
  lr: 1.0e-3
  min_epochs: 300

# @package _global_
# A class drawn along several paths (modes), learnt by the default GAN: latent codes from a
# mixture, each demonstration paired with its nearest sample and each sample with its nearest
# demonstration (README, "The GAN learner": several modes). generate() gives the expected
# trajectory (the paths' average), Learner.sample(label, n) distinct trajectories on the paths.
# This preset only picks the data and skips generalisation and the robot.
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

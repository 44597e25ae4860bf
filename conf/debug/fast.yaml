# @package _global_
# A run of seconds that touches every stage of the composed pipeline (dataset -> preprocess ->
# representation -> GAN -> generaliser -> robot -> metrics -> report) to check a setup, not a
# result: the GAN trains 3 epochs of 2 steps on 16-point trajectories, generate() averages 16
# draws, generation is timed once and no figures are drawn. It picks the GAN learner (its
# settings are the GAN's) and the kinematic robot (the UR5e's code path without its simulator,
# which takes half a minute); a group given on the command line (robot=ur5e) wins, and every
# other group stays as chosen.
#   lfdkit debug=fast
#   lfdkit dataset=lasa dataset.shape=Sshape debug=fast
defaults:
  - override /learner: gan
  - override /robot: kinematic

learner:
  n_points: 16
  width: 64
  epochs: 3
  min_epochs: 3
  steps_per_epoch: 2
  batch_size: 16
  latent_draws: 2
  estimate_draws: 16
  checkpoint_every: 0
  progress: false
timing_repeats: 1
report:
  figures: false

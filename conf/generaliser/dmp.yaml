# DMP baseline: the trajectory imitated by a DMP, rolled out to the new start and goal.
name: dmp
n_weights_per_dim: 30
alpha_y: 25.0
beta_y: 6.25
regularization: 0.0
# The library's smooth goal scaling (Pastor et al. 2009) instead of plain eq. 1.
smooth_scaling: false

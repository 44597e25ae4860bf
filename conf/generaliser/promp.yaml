# ProMP baseline: a weight distribution centred on the trajectory, with the demonstrations'
# covariance, conditioned on the new start, goal and via-points.
name: promp
n_weights_per_dim: 30
regularization: 1.0e-08
# Isotropic prior std of the weights, as a fraction of the trajectory's RMS radius.
prior_std: 0.1

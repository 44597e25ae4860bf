# ProMP baseline (movement_primitives): mean and covariance of per-demonstration weights.
name: promp
n_weights_per_dim: 30
regularization: 1.0e-08
# Load a saved learner folder instead of training.
checkpoint: null

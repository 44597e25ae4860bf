# Discrete DMP baseline (paper eq. 1, movement_primitives): one DMP per label, mean weights.
name: dmp
n_weights_per_dim: 30
alpha_y: 25.0
# beta_y = alpha_y / 4: critically damped.
beta_y: 6.25
# Ridge coefficient of the forcing-term regression.
regularization: 0.0
# Load a saved learner folder instead of training.
checkpoint: null

# The paper's GAN as section 3.3 and 4.1 state it, with only the fixes it needs to train at all
# (each named below). `learner=gan` is lfdkit's default; docs/gan.md and
# benchmarks/bench_ablation.py compare the two.
defaults:
  - gan
  - _self_

# Paper: the generator "takes one cell as input and expands to 512 cells in the hidden space"
# and T = G(z) with z from the latent space (eq. 17): one latent cell, plus the class one-hot
# when a model holds several classes.
latent_dim: 1
width: 512
depth: 1
# Paper: Adam with default settings, lr 1e-4, batches of 64, 300 epochs.
lr: 1.0e-4
batch_size: 64
epochs: 300
# Fix: an epoch is one pass over the data in the paper; a Bézier training set of 50
# trajectories is one batch of 64, and 300 steps do not train the networks. 5 steps per epoch.
steps_per_epoch: 5
# Eq. 16: a1 * adversarial + a2 * DILATE + a3 * jerk, DILATE between each generated trajectory
# and a ground-truth one (random pairing). The paper gives no weights: a1 = a2 = 1, and a3 at
# lfdkit's default (at 1e-6 the jerk gradient stalls an untemplated generator at a flat line).
alpha_adversarial: 1.0
alpha_dilate: 1.0
alpha_jerk: 1.0e-8
alpha_reconstruction: 0.0
# DILATE's beta and gamma: not given in the paper; lfdkit's defaults.
beta: 0.5
gamma: 0.01
pairing: random
latent: gaussian
# No R1 penalty, no instance noise, no template: the paper has none.
r1: 0.0
instance_noise: 0.0
template: false
# Paper: stop when the discriminator's accuracy converges to 0.5. Fix: that alone fires on a
# collapsed discriminator (at epoch 32 in one trial), so the rule also waits for the
# generator's objective to flatten (min_delta), as lfdkit's default does.
accuracy_tolerance: 0.1

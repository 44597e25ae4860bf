# The paper's GAN (section 3.3): conditional MLP generator and discriminator over whole
# trajectories; generator loss a1 * adversarial + a2 * DILATE + a3 * jerk (eq. 13-16), with an
# R1 penalty on the discriminator and DILATE comparing each demonstration with its nearest
# sample (docs/gan.md). Positions are normalised inside the learner (centre 0,
# RMS radius 1), so gamma and the weights mean the same on every dataset; generate() undoes it.
name: gan
# Samples of the trajectories the networks see and produce. Generation resamples (cubic
# spline) to the length of the training demonstrations or to the n_points asked for.
n_points: 32
# Latent vector (`latent` below); 0 = the paper's generator, whose only input is the class
# ("one cell"): one trajectory per class, no samples.
latent_dim: 4
width: 512
depth: 1
# Training (paper: Adam, lr 1e-4, batches of 64, 300 epochs). 5 steps per epoch.
epochs: 300
batch_size: 64
steps_per_epoch: 5
lr: 1.0e-3
lr_discriminator: null
# Loss weights a1, a2, a3 of eq. 16. The jerk is the mean squared third derivative in
# normalised time and normalised units (about 1e5 for a smooth letter).
alpha_adversarial: 1.0
alpha_dilate: 1.0
alpha_jerk: 1.0e-8
# a4 (not in the paper): mean squared pointwise distance between the pairs DILATE compares.
alpha_reconstruction: 10.0
# R1 penalty on the discriminator's input gradient at real trajectories (0: none).
r1: 1.0
# Std of Gaussian noise on the discriminator's inputs, in units of the demonstrations' spread
# about their class mean (0: none).
instance_noise: 0.0
# The generator adds each class's mean training trajectory to its output (false: the paper's
# plain MLP).
template: false
# DILATE: beta weighs the shape term (soft-DTW) against the temporal term; gamma is the
# soft-min smoothing in squared normalised units.
beta: 0.5
gamma: 0.01
# Early stop: the discriminator's clean accuracy, averaged over `patience` epochs, within
# accuracy_tolerance of 0.5, while the generator's objective (a2 DILATE + a3 jerk + a4 MSE)
# improves by less than min_delta (relative); never before min_epochs.
accuracy_tolerance: 0.1
patience: 20
min_delta: 1.0e-3
min_epochs: 50
# A generator loss this many times the first epoch's counts as diverged.
divergence_factor: 10000.0
# The generator kept is the moving average of its weights (decay per step; 0: last weights).
ema_decay: 0.99
seed: 0
device: auto
backend: auto
threads: 1
progress: true
checkpoint_every: 10
# Load a saved learner folder instead of training.
checkpoint: null
# Continue an interrupted training: true (the newest interrupted run of this same config under
# outputs/), or a run dir / checkpoint .pt file. The resumed run writes its own new run dir.
resume: false
# What DILATE and the MSE compare: cover (each demonstration with the nearest of latent_draws
# samples of its class), random (the paper: each sample with a random demonstration), nearest
# (cover, plus samples with their nearest demonstration).
pairing: cover
latent_draws: 8
# Latent distribution: mixture (one of latent_dim codes plus Gaussian noise of mixture_noise:
# separate clusters, which the generator maps onto separate paths of a class) or gaussian.
latent: mixture
mixture_noise: 0.075
# sample() scales the latent noise by this (1: the training distribution).
temperature: 1.0
# generate(): mean (E_z[G(c, z)] over estimate_draws samples), mode or zero (G(c, 0)).
estimate: mean
estimate_draws: 1024

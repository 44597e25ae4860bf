# The paper's GAN (section 3.3): conditional MLP generator and discriminator over whole
# trajectories; generator loss a1 * adversarial + a2 * DILATE + a3 * jerk (eq. 13-16), plus
# a4 * MSE, a class template and instance noise (not in the paper: README, "The GAN learner").
# Positions are normalised inside the learner (centre 0, RMS radius 1), so gamma and the weights
# mean the same on every dataset; generate() undoes it.
name: gan
# Samples of the trajectories the networks see and produce. Generation resamples (cubic
# spline) to the length of the training demonstrations or to the n_points asked for. Few
# samples keep the jerk term well conditioned for Adam and a step cheap.
n_points: 32
# Latent noise vector (the codes of `latent` below); 0 = the paper's generator, whose only
# input is the class ("one cell"): one trajectory per class, no samples.
latent_dim: 8
width: 512
depth: 1
# Training (paper: Adam, lr 1e-4, batches of 64, 300 epochs). 5 steps per epoch. lr 1e-3:
# at 1e-4 the latent codes take far longer to separate onto the paths of a class.
epochs: 300
batch_size: 64
# Batches per epoch (null: training-set size / batch_size).
steps_per_epoch: 5
lr: 1.0e-3
# Loss weights a1, a2, a3 of eq. 16. The jerk is the mean squared third derivative in
# normalised time and normalised units (about 1e5 for a smooth letter).
alpha_adversarial: 0.01
alpha_dilate: 1.0
alpha_jerk: 1.0e-9
# a4 (not in the paper): mean squared pointwise distance to the real trajectory, in squared
# normalised units; it keeps the demonstrations' timing, which DILATE's shape term ignores.
alpha_reconstruction: 30.0
# Std of the Gaussian noise on the discriminator's inputs, in units of the demonstrations'
# spread about their class mean (0: none); and the discriminator's own lr (null: lr), slower
# than the generator's (two time-scale updates): both keep its accuracy near 0.5.
instance_noise: 10.0
lr_discriminator: 1.0e-4
# The generator adds each class's mean training trajectory to its output (a fixed skip
# connection: the MLP learns the deviations); false: the paper's plain MLP.
template: true
# DILATE: beta weighs the shape term (soft-DTW) against the temporal term; gamma is the
# soft-min smoothing in squared normalised units. Small gamma: sharp shapes, weak timing
# gradient; gamma 0.003-0.01 with beta 0.5-0.8 follows the demonstrations' timing more closely.
beta: 0.9
gamma: 0.001
# Early stop: discriminator accuracy within accuracy_tolerance of 0.5 for `patience` epochs
# while the generator's objective (a2 DILATE + a3 jerk + a4 MSE) improves by less than
# min_delta (relative); never before min_epochs (the samples of a class drawn along several
# paths keep contracting onto their paths for 150-200 epochs after the losses look flat).
accuracy_tolerance: 0.1
patience: 20
min_delta: 1.0e-3
min_epochs: 150
# A generator loss this many times the first epoch's counts as diverged: training stops and
# keeps the last good weights.
divergence_factor: 10000.0
# The generator kept is the moving average of its weights (decay per step; 0: last weights).
ema_decay: 0.99
seed: 0
device: auto
# soft-DTW kernels: auto (numba on CPU, torch on GPU), numba or torch.
backend: auto
# CPU threads of torch and numba while training (more threads fight over 2 cores).
threads: 1
progress: true
# Training checkpoint (checkpoint/last.pt in the run dir) every this many epochs; 0: only when
# training ends or is stopped by Ctrl-C / SIGTERM.
checkpoint_every: 10
# Load a saved learner folder instead of training.
checkpoint: null
# Continue an interrupted training: true (the newest interrupted run of this same config under
# outputs/), or a run dir / checkpoint .pt file. The resumed run writes its own new run dir.
resume: false
# Pairing (README, "The GAN learner": several modes): nearest (needs latent_dim > 0) compares
# each demonstration with the nearest of latent_draws samples of its class (one per latent
# code), and each sample with its nearest demonstration, so a class drawn along several paths
# gets samples on every path and none between them; random (the paper) compares each sample
# with a random demonstration of its class, which pulls every sample to the class's mean. The
# latent mean (latent vector 0), which generate() returns, learns the class's pointwise mean by
# the MSE term (against the class's mean training trajectory), with mean_dilate times DILATE
# (against random demonstrations) to keep its shape sharp where timing varies.
pairing: nearest
latent_draws: 8
mean_dilate: 0.1
# Latent distribution: gaussian, or mixture (one of latent_dim codes plus a little noise; the
# generator maps codes to separate paths and leaves nothing between them).
latent: mixture
# sample() scales the latent noise by this (not training: the truncation trick). At 1 a few
# samples from the tails of the noise fall between paths; at 0.5 none did (bench_modes); 0: the
# bare codes, latent_dim distinct trajectories per class.
temperature: 0.5

# GMR baseline (gmr): a Gaussian mixture over (phase, position), regressed on phase.
name: gmr
n_components: 15
# Each demonstration is subsampled to at most this many points before EM.
max_samples_per_demo: 250
n_iter: 100
seed: 0
# BLAS threads during EM: gmr runs 15-50x slower with several threads on 2 cores.
blas_threads: 1
# Load a saved learner folder instead of training.
checkpoint: null

# @package _global_
# Optuna search (hydra-optuna-sweeper, TPE) over the GAN's loss weights a1-a3 (eq. 16),
# DILATE's beta and gamma (eq. 13-14) and the learning rate. Every trial trains on the first 3
# demonstrations of one LASA shape and returns `objective`, the DTW of the generated
# trajectory to demonstrations 3 and 4 (the validation split), which the sweeper minimises.
# Demonstrations 5 and 6 are never loaded: they are the test split of every benchmark
# (table1, lasa_benchmark, benchmarks/bench_lasa.py), and parameters chosen on them would
# score the benchmarks on data the choice has seen (tests/test_protocol.py checks it).
#   lfdkit -m experiment=tune_gan                       (trials one after another)
#   lfdkit -m experiment=tune_gan hydra/launcher=joblib hydra.sweeper.n_jobs=2
# The best parameters and value are written to <sweep dir>/optimization_results.yaml.
# Under Adam only the ratios of a1, a2 and a3 matter much (scaling all three by c scales the
# gradients by c, which Adam normalises away). A plain override fixes a parameter and drops it
# from the search (learner.alpha_dilate=1.0); a sweep override replaces its range
# ("learner.lr=tag(log, interval(1e-4, 1e-3))").
defaults:
  - override /dataset: lasa
  - override /preprocess: planar
  - override /learner: gan
  - override /generaliser: none
  - override /robot: none
  - override /hydra/sweeper: optuna
  - override /hydra/sweeper/sampler: tpe

dataset:
  shape: Sshape
  # The benchmarks' training demonstrations only: 0-2 train, 3-4 validate (split.n_test).
  demos: [0, 1, 2, 3, 4]
split:
  n_test: 2
metrics: [dtw, mse]
# The metrics.json value the sweep minimises (dotted path).
objective: reproduction.dtw
learner:
  progress: false
report:
  figures: false

study: tune_gan

hydra:
  sweeper:
    direction: minimize
    study_name: tune_gan
    # e.g. sqlite:///outputs/tune_gan.db keeps the study, to resume or extend it later.
    storage: null
    n_trials: 40
    # Trials per batch handed to the launcher at once (parallel with joblib, submitit, ray).
    n_jobs: 1
    sampler:
      seed: 0
      n_startup_trials: 10
    params:
      learner.alpha_adversarial: tag(log, interval(0.01, 1.0))
      learner.alpha_dilate: tag(log, interval(0.1, 10.0))
      learner.alpha_jerk: tag(log, interval(1.0e-9, 1.0e-6))
      learner.beta: interval(0.1, 0.9)
      learner.gamma: tag(log, interval(0.001, 0.1))
      learner.lr: tag(log, interval(1.0e-5, 1.0e-2))

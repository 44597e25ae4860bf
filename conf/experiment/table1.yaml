# @package _global_
# Table 1 of the paper: reproduction of LASA shapes by every learner, trained on clean and on
# noisy demonstrations (Gaussian noise sigma in LASA units, training demonstrations only) and
# scored on held-out clean demonstrations: MSE, DTW and generation time.
# Every learner runs on both representations, one row each ("promp raw", "promp bezier"):
#   raw     the noisy resampled demonstrations, the input the baselines' libraries expect;
#   bezier  lfdkit's Bezier reconstruction (smoothed, with augmented copies), its own input.
# The protocol's rows are gan bezier, gan_paper bezier (the paper's GAN as it states it, with the
# fixes it needs to train: conf/learner/gan_paper.yaml) and mean bezier against dmp raw, promp
# raw and gmr raw;
# the other five say what the representation does for each learner (a baseline on the Bezier
# set) and what the learner does on its own (the GAN on the raw demonstrations).
#   lfdkit -m experiment=table1            (summary.md/csv and summary_grid.png in the sweep dir)
#   lfdkit summary outputs/multirun/table1/<date>/<time-runid>   rebuilds the summary
defaults:
  - override /dataset: lasa
  - override /preprocess: none
  - override /learner: mean
  - override /generaliser: none
  - override /robot: none

# Noise goes on the resampled demonstrations, before normalisation: sigma is in the dataset's
# units and is the noise the learners see.
preprocess:
  filters:
    resample: {n_points: 200, by: time}
    noise: {sigma: 0.0, seed: 0}
    normalize: {mode: minmax}
split:
  # 5 demonstrations of each shape train, the last 2 are the test set.
  n_test: 2
metrics: [mse, dtw]

summary:
  title: "Table 1: reproduction of LASA shapes (held-out demonstrations)"
  # choices.learner: the learner option (gan_paper is a preset of the gan plugin).
  rows: [choices.learner, representation.name]
  # The protocol's rows first, each learner on its own input; then the swapped inputs.
  order: [gan bezier, gan_paper bezier, mean bezier, dmp raw, promp raw, gmr raw, gan raw, gan_paper raw, mean raw, dmp bezier, promp bezier, gmr bezier]
  columns: preprocess.filters.noise.sigma
  metrics:
    MSE: reproduction.mse
    DTW: reproduction.dtw
    Generation (ms): generation_ms
  panels: [dataset.shape, preprocess.filters.noise.sigma]
  notes:
    - "Generation (ms): the median time of one generate() call. gan, gan_paper and mean return a
      trajectory computed once when fitting (per class); dmp integrates its rollout, promp
      evaluates its weights' mean and gmr conditions on time at every call."

study: table1

hydra:
  sweeper:
    params:
      learner: gan,gan_paper,dmp,promp,gmr,mean
      representation: raw,bezier
      dataset.shape: Angle,CShape,GShape,Sshape
      preprocess.filters.noise.sigma: 0.0,3.0

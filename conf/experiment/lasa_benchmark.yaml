# @package _global_
# Issue 12's benchmark as a sweep: every learner x the 30 LASA shapes x noise sigma {0, 1, 2}.
# Each job resamples the 7 demonstrations by time to 200 points (LASA units), adds Gaussian
# noise of sigma to the 5 training demonstrations only and scores the generated trajectory on
# the 2 held-out clean ones (MSE, DTW). The lfdkit learners (gan, mean) see the Bezier training
# set; give the baselines the noisy resampled demos as their libraries expect with
# representation=raw (see benchmarks/bench_lasa.py, which also scores against the clean mean
# and prints ratios to the best peer, in one process).
#   lfdkit -m experiment=lasa_benchmark                          (450 jobs, one after another)
#   lfdkit -m experiment=lasa_benchmark hydra/launcher=joblib    (or submitit_slurm, ray)
defaults:
  - override /dataset: lasa
  - override /preprocess: none
  - override /learner: mean
  - override /generaliser: none
  - override /robot: none

preprocess:
  filters:
    resample: {n_points: 200, by: time}
    noise: {sigma: 0.0, seed: 0}
split:
  n_test: 2
metrics: [mse, dtw]
report:
  figures: false

summary:
  title: "LASA benchmark: 30 shapes, held-out clean demonstrations"
  rows: learner.name
  order: [gan, mean, promp, dmp, gmr]
  columns: preprocess.filters.noise.sigma
  metrics:
    MSE: reproduction.mse
    DTW: reproduction.dtw
    Generation (ms): generation_ms
  panels: [dataset.shape, preprocess.filters.noise.sigma]
  # A second table ranks the methods in every column (1: the lowest mean).
  ranks: true

study: lasa_benchmark

hydra:
  sweeper:
    params:
      learner: gan,mean,promp,dmp,gmr
      dataset.shape: Angle,BendedLine,CShape,DoubleBendedLine,GShape,heee,JShape,JShape_2,Khamesh,Leaf_1,Leaf_2,Line,LShape,NShape,PShape,RShape,Saeghe,Sharpc,Sine,Snake,Spoon,Sshape,Trapezoid,Worm,WShape,Zshape,Multi_Models_1,Multi_Models_2,Multi_Models_3,Multi_Models_4
      preprocess.filters.noise.sigma: 0.0,1.0,2.0

# @package _global_
# Table 2 of the paper: generalisation to a start and goal far from the demonstrations
# (LASA units; the demonstrations lie within about [-50, 50]^2 and end at the origin). Every
# generaliser adapts the same learned trajectory (learner=mean by default; add learner=gan to
# generalise the GAN's): DCA, Procrustes shape error, start/goal error and time.
#   lfdkit -m experiment=table2
# The affine rows use the paper's eq. 21 (off_chord=kept); the similarity variant:
#   lfdkit -m experiment=table2 generaliser=affine generaliser.off_chord=scaled
defaults:
  - override /dataset: lasa
  - override /learner: mean
  - override /generaliser: affine

split:
  n_test: 0
metrics: [mse]

summary:
  title: "Table 2: generalisation to far start and goal points"
  # off_chord labels the affine rows (kept: the paper; scaled: a similarity map).
  rows: [generaliser.name, generaliser.off_chord]
  order: [affine kept, affine scaled, dmp, promp]
  metrics:
    DCA: generalisation.dca
    Procrustes: generalisation.procrustes
    Start error: generalisation.start_error
    Goal error: generalisation.goal_error
    Time (ms): generalisation.time_ms
  panels: [dataset.shape]

hydra:
  sweep:
    dir: ${hydra.runtime.cwd}/outputs/multirun/table2/${now:%Y-%m-%d_%H-%M-%S}-${lfdkit.run_id:}
  sweeper:
    params:
      generaliser: affine,dmp,promp
      dataset.shape: Angle,CShape,GShape,Sshape
      generaliser.start: "[-120,100],[100,150]"
      generaliser.goal: "[80,-60],[150,40]"
  callbacks:
    summary:
      _target_: lfdkit.experiments.summary.SummaryCallback

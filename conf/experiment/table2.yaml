# @package _global_
# Table 2 of the paper: generalisation to a start and goal far from the demonstrations
# (LASA units; the demonstrations lie within about [-50, 50]^2 and end at the origin). Every
# generaliser adapts the same trajectory, learned by the GAN (learner=mean for a quick look):
# DCA, Procrustes shape error, start/goal error and time. Two affine rows: 'affine scaled'
# (lfdkit's default, a similarity map) and 'affine kept' (eq. 21 taken literally, the paper).
#   lfdkit -m experiment=table2
defaults:
  - override /dataset: lasa
  - override /preprocess: planar
  - override /learner: gan
  - override /generaliser: affine
  - override /robot: none

split:
  n_test: 0
metrics: [mse]

summary:
  title: "Table 2: generalisation to far start and goal points"
  # off_chord labels the affine rows (kept: the paper; scaled: a similarity map).
  rows: [generaliser.name, generaliser.off_chord]
  order: [affine scaled, affine kept, dmp, promp]
  metrics:
    DCA: generalisation.dca
    Procrustes: generalisation.procrustes
    Start error: generalisation.start_error
    Goal error: generalisation.goal_error
    Time (ms): generalisation.time_ms
  panels: [dataset.shape]

study: table2

hydra:
  sweeper:
    params:
      generaliser: affine,affine_kept,dmp,promp
      dataset.shape: Angle,CShape,GShape,Sshape
      task.start: "[-120,100],[100,150]"
      task.goal: "[80,-60],[150,40]"

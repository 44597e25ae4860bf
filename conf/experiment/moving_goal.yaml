# @package _global_
# A goal that moves while the arm draws (issue 15). The learned '7' (mean learner; 80 mm tall on
# the table) is drawn while its goal stays (static), drifts, jumps or circles, in dataset units
# (mm) from the trajectory's end. affine: at every control tick the rest of the path is re-mapped
# by a similarity from the current command to the current goal and re-timed; dmp: the peer, a
# DMP stepped with the current goal; each with and without predict_goal (the goal extrapolated
# at its recent velocity to when the path ends). The kinematic robot by default (seconds); on
# the arm:
#   lfdkit -m experiment=moving_goal
#   lfdkit -m experiment=moving_goal robot=ur5e robot.camera_frames=0
defaults:
  - override /dataset: handwriting
  - override /preprocess: planar
  - override /learner: mean
  - override /generaliser: none
  - override /robot: kinematic

dataset:
  shape: "7"
split:
  n_test: 0
metrics: [mse]
timing_repeats: 1

variant: drift
variants:
  static: {motion: none, velocity: [0.0, 0.0], jump_s: 1.0, offset: [0.0, 0.0], radius: 0.0}
  drift: {motion: drift, velocity: [4.0, -2.0], jump_s: 1.0, offset: [0.0, 0.0], radius: 0.0}
  jump: {motion: jump, velocity: [0.0, 0.0], jump_s: 1.0, offset: [6.0, 4.0], radius: 0.0}
  circle: {motion: circle, velocity: [0.0, 0.0], jump_s: 1.0, offset: [0.0, 0.0], radius: 4.0}
robot:
  replan: affine
  goal_motion: ${variants.${variant}.motion}
  goal_velocity: ${variants.${variant}.velocity}
  goal_jump_s: ${variants.${variant}.jump_s}
  goal_offset: ${variants.${variant}.offset}
  goal_radius: ${variants.${variant}.radius}
  goal_period_s: 2.0

summary:
  title: "Moving goal: re-planned at every control tick"
  # A row per re-planner and goal (the current one, or extrapolated from its motion) and
  # variant (layout: long), a column per metric.
  rows: [robot.replan, robot.predict_goal]
  values:
    robot.predict_goal: {false: "(current goal)", true: "(predicted goal)"}
  order: [affine (current goal), affine (predicted goal), dmp (current goal), dmp (predicted goal)]
  columns: variant
  layout: long
  metrics:
    Goal error (mm): robot.online.final_goal_error_mm
    Shape (Procrustes): robot.online.shape_procrustes
    Max step (mm): robot.online.max_step_mm
    Re-plan p99 (ms): robot.online.replan_ms_p99
    Tracking RMS (mm): robot.tracking_rms_mm
  panels: [variant]

study: moving_goal

hydra:
  sweeper:
    params:
      robot.replan: affine,dmp
      robot.predict_goal: false,true
      variant: static,drift,jump,circle

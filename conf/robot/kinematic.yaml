# An ideal arm in the UR5e's cell: the same mapping, reach check and timing as robot=ur5e, with
# perfect tracking and no simulator (fast tests of the robot stage).
name: kinematic
origin: [0.0, 0.0, 0.805]
orientation_deg: [0.0, 0.0, 90.0]
scale: 0.002
max_speed: 0.08
max_acceleration: 0.5
timing: max_speed
control_freq: 50
# auto: a drawing that would leave the arm's workspace is centred on origin and, if it
# must, shrunk (to 1/10 at most) until it fits; fixed: origin and scale as given.
placement: auto
# Online re-planning: none (draw the plan as it is), affine (at every control tick the rest of
# the path is re-mapped by a similarity from the current command to the current goal, and
# re-timed) or dmp (the peer: a DMP stepped with the current goal).
replan: none
# The goal's motion in dataset units from the trajectory's end: none, drift (goal_velocity
# units/s), jump (by goal_offset at goal_jump_s s), circle (goal_radius units, one turn per
# goal_period_s s).
goal_motion: none
goal_velocity: [0.0, 0.0]
goal_jump_s: 1.0
goal_offset: [0.0, 0.0]
goal_radius: 0.0
goal_period_s: 2.0
# Map the rest of the path to the goal extrapolated at its recent velocity to when the path
# ends (meets a steadily moving goal with the shape nearly kept; a turning goal is better left
# unpredicted).
predict_goal: false

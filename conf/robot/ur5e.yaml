# A simulated UR5e (robosuite 1.5.2, MuJoCo; needs the sim extra) draws the trajectory on a plane
# above its table with absolute end-effector pose control, the pen perpendicular to the plane.
# The dataset origin goes to `origin` (metres, world frame); the plane's axes are rotated by
# `orientation_deg` (roll, pitch, yaw; the default maps dataset x to world +y and y to -x, so
# letters read upright from the front camera); `scale` is metres per dataset unit (2 mm per mm
# doubles the built-in 40 mm handwriting). Every point is checked against the arm's reach first.
name: ur5e
origin: [0.0, 0.0, 0.805]
orientation_deg: [0.0, 0.0, 90.0]
scale: 0.002
# Pen speed limit (m/s) and tangential/centripetal acceleration limit (m/s^2).
max_speed: 0.08
max_acceleration: 0.5
# max_speed: as fast as the limits allow; demonstration: the trajectory's own pace, slowed to
# max_speed where needed.
timing: max_speed
control_freq: 50
# auto: a drawing that would leave the arm's workspace is centred on origin and, if it
# must, shrunk (to 1/10 at most) until it fits; fixed: origin and scale as given.
placement: auto
# OSC stiffness (1/s^2) and damping ratio; feedforward cancels the controller's lag.
kp: 2000.0
damping_ratio: 1.5
feedforward: true
settle_s: 0.5
# Offscreen frames of the arm writing (figures/robot_frames.png and robot.gif); 0 = no OpenGL.
camera_frames: 16
frame_size: [480, 360]
camera_view: [220.0, -50.0, 0.7]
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

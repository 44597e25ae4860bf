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

# The simulated UR5e when robosuite is installed (the sim extra), else the kinematic robot
# (perfect tracking, no simulator); a log line says which. Takes robot=ur5e's parameters.
defaults:
  - ur5e
  - _self_

name: auto

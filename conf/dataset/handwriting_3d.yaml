# The built-in handwriting recorded in 3D, as the paper's UR5 recordings: the characters written
# on a tilted board, read with sensor noise (0.15 mm) and spikes (0.5 % of the samples, 12-24 mm).
# The board lies in the robot's drawing frame, 30 mm above the drawing plane, so the default
# robot draws what was recorded. Use it with preprocess=robot3d (mad -> svd_plane -> ...).
defaults:
  - handwriting
  - _self_

as_3d: true
plane_origin_mm: [0.0, 0.0, 30.0]

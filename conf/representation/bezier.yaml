# Least-squares Bezier fit (paper eq. 12) used to resample and augment the demonstrations.
name: bezier
method: quadratic
n_segments: 24
continuity: 1
degree: 15
n_points: null
n_augment: 9
time_warp: 0.05
# Copies mixing two demos' control points (false: two demos drawn along different paths
# would mix into copies between the paths).
mix: false
jitter: 0.0
# Penalty on the control points' second differences: gcv (chosen per class by generalised
# cross-validation) or a fixed relative value (0: plain least squares).
smoothing: gcv

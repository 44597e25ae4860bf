# 3D recordings (paper section 3.2.1): MAD outlier clipping, SVD plane projection to 2D,
# resampling and normalisation. window: null gives the paper's global MAD bounds; a sliding
# window also catches spikes that stay inside a coordinate's overall range.
filters:
  mad: {a: 1.4826, b: 3.0, window: 11}
  svd_plane: {}
  resample: {n_points: 200, by: time}
  normalize: {mode: minmax}

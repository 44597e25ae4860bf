# The default: the paper's chain for 3D recordings (robot3d: MAD outlier clipping, SVD plane
# projection to 2D, resampling, normalisation), whose SVD plane step runs only on 3-D input
# (`dims: [3]`), so 2-D drawings (LASA, a folder of 2-D files) go through MAD, resampling and
# normalisation without it. preprocess=robot3d insists on 3-D input; preprocess=planar is the
# chain without MAD.
filters:
  mad: {a: 1.4826, b: 3.0, window: 11}
  svd_plane: {dims: [3]}
  resample: {n_points: 200, by: time}
  normalize: {mode: minmax}

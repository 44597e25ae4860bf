# Like `planar`, with the example user plugin plugins/savgol.py smoothing first.
plugins: [plugins/savgol.py]
filters:
  savgol: {window: 21, order: 3}
  resample: {n_points: 200, by: time}
  normalize: {mode: minmax}

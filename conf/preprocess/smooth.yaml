# Like `planar`, with the example user plugin plugins/savgol.py smoothing first (`lfdkit:`:
# the file shipped with lfdkit, never one of that name in the working directory).
plugins: ["lfdkit:plugins/savgol.py"]
filters:
  savgol: {window: 21, order: 3}
  resample: {n_points: 200, by: time}
  normalize: {mode: minmax}

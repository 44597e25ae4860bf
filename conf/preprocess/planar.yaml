# 2D demonstrations: resample to a fixed length, then normalise (both undone in the report).
filters:
  resample: {n_points: 200, by: time}
  normalize: {mode: minmax}

# A folder of your own demonstrations (.csv with an x,y[,z][,t] header, .npy, .npz); see README.
name: files
path: ???
units: unit
rate_hz: 100.0
label: null
# A file that cannot be used (unreadable, corrupt, bad header or values, other dimensionality):
# raise = stop with an error naming the file and line; skip = leave it out with a warning, and
# count it in metrics.json under dataset.skipped / dataset.skipped_files.
on_error: raise

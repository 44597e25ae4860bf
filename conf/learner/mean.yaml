# Time-aligned mean of the demonstrations: the reference every learner must beat.
name: mean
n_points: null
# Load a saved learner folder instead of training (e.g. outputs/<run>/learner).
checkpoint: null

# The run's own files only: the learner's per-epoch rows in <learner>_training.csv
# (gan_training.csv), the parameters and final metrics in config.yaml and metrics.json.
name: csv

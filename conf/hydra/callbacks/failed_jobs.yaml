# Ends a multirun with exit code 2 and one `lfdkit: error:` line naming every job that failed
# (it left error.txt or no metrics.json in its output dir), whichever launcher ran it.
failed_jobs:
  _target_: lfdkit.experiments.launchers.FailedJobsCallback

# lfdkit's multirun callbacks, whichever launcher ran the jobs (Hydra calls them in reverse
# order when the multirun ends, so the summary is written before the failed-jobs check exits):
# - summary: writes summary.md / summary.csv / jobs.csv / summary_grid.png into the sweep dir
#   (an experiment's `summary:` node gives its table; any other multirun gets one row per job
#   with its overrides, status and main metrics);
# - failed_jobs: ends the multirun with exit code 2 and one `lfdkit: error:` line naming every
#   job that failed (it left error.txt or no metrics.json in its output dir).
failed_jobs:
  _target_: lfdkit.experiments.launchers.FailedJobsCallback
summary:
  _target_: lfdkit.experiments.summary.SummaryCallback

# No preprocessing (demonstrations must already have equal lengths for most learners).
filters: {}

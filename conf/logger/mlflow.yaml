# csv, and an MLflow run: parameters, the GAN's losses per epoch, the final metrics.
# pip install lfdkit[loggers].
name: mlflow
# Where runs are stored; null: the local file store outputs/mlruns under the working
# directory, no server needed (mlflow ui --backend-store-uri outputs/mlruns).
tracking_uri: null
# MLflow experiment; null: the run's study, else "lfdkit".
experiment: null

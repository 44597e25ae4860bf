# csv, and a TensorBoard event file in <run dir>/<folder>: the GAN's losses per epoch, the
# final metrics and the config (tensorboard --logdir outputs). pip install lfdkit[loggers].
name: tensorboard
folder: tensorboard

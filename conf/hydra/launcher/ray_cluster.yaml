# The Ray launcher (hydra-ray-launcher) connected to a Ray cluster that is already running,
# instead of starting a private one:
#   lfdkit -m hydra/launcher=ray_cluster hydra.launcher.ray.init.address=HEAD_IP:6379 \
#     hydra.sweep.dir=/shared/absolute/path ...
# address: `auto` takes $RAY_ADDRESS, else the cluster started on this machine by `ray start`;
# HEAD_IP:6379 from a cluster node; ray://HEAD_IP:10001 (Ray Client) from outside the cluster.
# Workers run in the folder `ray start` ran in, so the sweep dir must be an absolute path that
# the driver and every node share.
# object_store_memory must be null: the plugin otherwise asks for 75 MB, and ray.init refuses
# ("When connecting to an existing cluster, object_store_memory must not be provided").
defaults:
  - ray

ray:
  init:
    address: auto
    object_store_memory: null

# A sweep's jobs on a running Ray cluster (README, "On a cluster"): Hydra's Ray launcher joined to it.
#   embodied -m experiment=demo seed='range(100)' hydra/launcher=ray_cluster
# The launcher asks ray.init for a 75 MB object store unless told otherwise, which Ray refuses when it
# joins a cluster ("object_store_memory must not be provided"): null leaves the cluster's own.
defaults:
  - ray
  - _self_
ray:
  init:
    address: auto            # the cluster started on this machine (`ray start --head`); RAY_ADDRESS wins
    object_store_memory: null

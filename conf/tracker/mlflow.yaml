# @package _global_
# tracker=mlflow: each run (and each job of a sweep, as a child of the sweep's run) is logged to MLflow
# (framework/tracking.py): parameters, metrics, learning curves, the run folder's files. Needs the
# [mlflow] extra (make setup installs it); `mlflow ui --backend-store-uri outputs/mlruns` opens the store.
hydra:
  callbacks:
    tracker:
      _target_: framework.tracking.MlflowTracker
      store: outputs/mlruns   # a folder (a local file store, no server) or any MLflow tracking URI

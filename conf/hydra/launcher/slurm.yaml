# A sweep's jobs as SLURM jobs (README, "On a cluster"), through Hydra's submitit launcher; an example to
# adapt, not tested here (no SLURM on this machine). Needs `pip install hydra-submitit-launcher`.
#   embodied -m experiment=exploration_nn_comparison seed='range(10)' hydra/launcher=slurm \
#            hydra.launcher.partition=<partition> hydra.sweep.dir=/shared/sweeps/table14
# The sweep folder must be on a file system the compute nodes share (each job writes its own folder).
defaults:
  - submitit_slurm
  - _self_
timeout_min: 240          # a job's time limit (evolve's runs checkpoint every generation: `embodied resume` continues)
nodes: 1
tasks_per_node: 1
cpus_per_task: 16         # an evolve job fits its runs side by side on the cores it gets (runner.workers: null)
mem_gb: 16
array_parallelism: 64     # jobs of the sweep running at once
submitit_folder: ${hydra.sweep.dir}/.submitit/%j

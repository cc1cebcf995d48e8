# The root config. Each role is a config group whose option is a node naming a registered component
# (`plugin: <name>`) plus its parameters; an experiment (conf/experiment/*.yaml) only overrides.
defaults:
  - _self_
  - robot: null
  - world: null
  - controller: null
  - learner: null
  - task: null
  - localizer: null
  - planner: null
  - task_planner: null
  - runner: null
  - experiment: null

# Names the run directory; experiments set it to their own name.
name: run
# The one seed; every component gets its own generator spawned from it (RunContext.rng(name)).
seed: 0
plugins:
  paths: []       # local folders of plugin modules (*.py with a register_components hook)
  strict: false   # true: a plugin that fails to import is an error instead of a warning

hydra:
  run:
    dir: outputs/runs/${now:%Y-%m-%d_%H-%M-%S}_${name}
  sweep:
    dir: outputs/sweeps/${now:%Y-%m-%d_%H-%M-%S}_${name}
    subdir: ${hydra.job.num}
  job:
    name: ${name}   # names the run's log file
    chdir: false
  callbacks:
    summary:
      _target_: framework.sweep.SweepSummary

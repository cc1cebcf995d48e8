# The root config. Each role is a config group whose option is a node naming a registered component
# (`plugin: <name>`) plus its parameters; an experiment (conf/experiment/*.yaml) only overrides.
defaults:
  - tracker: null   # tracker=mlflow (conf/tracker/); before _self_, so that its callback ends after the summary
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
# The metric each job returns to the sweeper, dotted for a nested one: hydra/sweeper=optuna optimises
# it (in the direction of hydra.sweeper.direction, minimize by default) and summary.md marks the best job.
objective: null
# true: each run (and a sweep, at its end) writes a self-contained report.html (`embodied report FOLDER` later).
report: false

hydra:
  # unique_dir claims the folder atomically (a suffix -2, -3, ... when another run took the name).
  run:
    dir: ${unique_dir:outputs/runs/${now:%Y-%m-%d_%H-%M-%S}_${name}}
  sweep:
    dir: ${unique_dir:outputs/sweeps/${now:%Y-%m-%d_%H-%M-%S}_${name}}
    subdir: ${hydra.job.num}
  help:
    app_name: embodied
    header: "embodied: run, sweep and extend embodied-agent experiments (embodied experiment=NAME)"
    footer: "More: README.md, `embodied plugins`, `embodied resume SWEEP_DIR`. Powered by Hydra (https://hydra.cc)."
  job:
    name: ${name}   # names the run's log file
    chdir: false
  callbacks:
    summary:
      _target_: framework.sweep.SweepSummary
  # The launching process: what libraries log as a sweeper imports them (alembic's "setup plugin ..."
  # lines, through Optuna) goes to the sweep folder's multirun.log, not the console (framework/logs.py).
  hydra_logging:
    handlers:
      sweep_log: {class: framework.logs.SweepLog, formatter: simple}
    loggers:
      alembic: {level: INFO, handlers: [sweep_log], propagate: false}

# Independent learner runs on a task (plugins/runners/evolve.py): checkpoints every generation, resume,
# figures/fitness.png, table.md; the schema's defaults (10 runs, no test arena).
defaults:
  - base_evolve
  - _self_
plugin: evolve

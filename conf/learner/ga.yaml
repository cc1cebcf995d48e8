# The thesis' genetic algorithm (plugins/learners/ga.py); every default is the schema's (GAConfig).
defaults:
  - base_ga
  - _self_
plugin: ga

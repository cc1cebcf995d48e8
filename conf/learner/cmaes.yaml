# CMA-ES through the cma package (plugins/learners/cmaes.py); every default is the schema's (CMAESConfig).
defaults:
  - base_cmaes
  - _self_
plugin: cmaes

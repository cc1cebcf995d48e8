# Thesis 1.5 (plugins/tasks/collective_homing.py): three robots, one network, T = L x M1 x M2; the schema's defaults.
defaults:
  - base_collective_homing
  - _self_
plugin: collective_homing

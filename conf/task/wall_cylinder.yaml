# Thesis 1.6 (plugins/tasks/wall_cylinder.py): +1 near the cylinder, +0.5 near a wall; the schema's defaults.
defaults:
  - base_wall_cylinder
  - _self_
plugin: wall_cylinder

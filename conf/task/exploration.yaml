# Thesis 1.4.4 (plugins/tasks/exploration.py): a random zone per trial from four starts; the schema's defaults.
defaults:
  - base_exploration
  - _self_
plugin: exploration

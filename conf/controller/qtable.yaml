# Selected with `controller=qtable`; every parameter and its default come from the schema in
# plugins/controllers/qtable.py.
defaults:
  - base_qtable
  - _self_
plugin: qtable

# Selected with `controller=mlp`; every parameter and its default come from the schema in
# plugins/controllers/mlp.py.
defaults:
  - base_mlp
  - _self_
plugin: mlp

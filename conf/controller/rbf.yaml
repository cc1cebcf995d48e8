# Selected with `controller=rbf`; every parameter and its default come from the schema in
# plugins/controllers/rbf.py.
defaults:
  - base_rbf
  - _self_
plugin: rbf

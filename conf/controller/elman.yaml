# Selected with `controller=elman`; every parameter and its default come from the schema in
# plugins/controllers/elman.py.
defaults:
  - base_elman
  - _self_
plugin: elman

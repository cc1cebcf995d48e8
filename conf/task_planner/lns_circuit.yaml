# The LNS (thesis 3.2.3) repairing with the CP-SAT circuit model.
defaults:
  - base_lns
  - _self_
plugin: lns
inner: {plugin: cpsat_circuit}

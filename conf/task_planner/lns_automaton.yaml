# The LNS (thesis 3.2.3) repairing with the automaton model, as in the thesis' 40 + 3 experiment.
defaults:
  - base_lns
  - _self_
plugin: lns
inner: {plugin: cpsat_automaton}

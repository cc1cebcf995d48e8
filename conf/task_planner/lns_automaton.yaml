# The LNS (thesis 3.2.3) repairing with the automaton model, as in the thesis' 40 + 3 experiment.
plugin: lns
inner: {plugin: cpsat_automaton}
path_length: 5
slice_s: 1.0
temperature: 0.01
cooling: 0.95
seed: 0
diversify: true

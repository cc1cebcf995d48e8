# The LNS (thesis 3.2.3) repairing with the CP-SAT circuit model.
plugin: lns
inner: {plugin: cpsat_circuit}
path_length: 5
slice_s: 1.0
temperature: 0.01
cooling: 0.95
seed: 0
diversify: true

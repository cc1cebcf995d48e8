# Large neighbourhood search (thesis 3.2.3) over a CP-SAT model.
plugin: lns
inner: {plugin: cpsat_flow}   # cpsat_flow, cpsat_automaton or cpsat_circuit, with their parameters
path_length: 5                # arcs removed per move (thesis: 5)
slice_s: 1.0                  # seconds per repair (thesis: 1 s)
temperature: 0.01             # initial temperature, fraction of the first cost
cooling: 0.95
seed: 0
diversify: true               # a repair must differ from the removed path

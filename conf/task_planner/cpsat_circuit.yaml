# CP-SAT: circuit over the wastes with best-collector reload arcs (the fastest exact CP model)
plugin: cpsat_circuit
num_workers: 1      # 1 is deterministic up to the time limit
seed: 0
resolution: 100000  # the longest arc in integer units
log: false

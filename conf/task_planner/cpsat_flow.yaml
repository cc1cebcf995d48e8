# CP-SAT: the thesis' network-flow model (eq. 3.1-3.12), lazy sub-tour cuts
plugin: cpsat_flow
num_workers: 1      # 1 is deterministic up to the time limit
seed: 0
resolution: 100000  # the longest arc in integer units
log: false

# CP-SAT: the thesis' finite-state-automaton model (eq. 3.13-3.22), min-dom search, greedy first solution.
plugin: cpsat_automaton
num_workers: 1
seed: 0
resolution: 100000
log: false
fixed_search: false  # true: only the thesis' min-dom search, no CP-SAT portfolio

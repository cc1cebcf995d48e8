# The fastest exact planner: subset DP when it fits, else iterated local search then the CP-SAT
# circuit model (anytime; proven optimal where the DP or CP-SAT proves it).
plugin: hybrid
max_states: 2.0e7
proof_max_states: 2.0e8  # bounded DP proof after the local search (1.6 GB at most); 0: never
ls_share: 0.2       # share of the limit for the local search before CP-SAT
ls_only_above: 30   # more wastes than this: local search only
num_workers: 1
seed: 0
resolution: 100000

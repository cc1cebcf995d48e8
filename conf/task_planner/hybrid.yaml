# The fastest exact planner: subset DP when it fits, else the CP-SAT circuit model (anytime).
plugin: hybrid
max_states: 2.0e7
num_workers: 1
seed: 0
resolution: 100000

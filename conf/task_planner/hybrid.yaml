# The fastest exact planner: subset DP when it fits, else iterated local search then the CP-SAT
# circuit model (anytime; proven optimal where the DP or CP-SAT proves it).
# Schema defaults (plugins/task_planners/hybrid.py): max_states 2e7, proof_max_states 2e8 (the bounded
# DP proof after the local search, 1.6 GB at most; 0: never), ls_share 0.2, ls_only_above 30 wastes.
defaults:
  - base_hybrid
  - _self_
plugin: hybrid

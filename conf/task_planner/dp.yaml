# Exact subset DP (the tests' oracle); small instances only (2^K * K * cap states, max_states 2e7 = 160 MB).
defaults:
  - base_dp
  - _self_
plugin: dp

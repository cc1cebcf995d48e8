# Exact subset DP (the tests' oracle); small instances only (2^K * K * cap states).
plugin: dp
max_states: 2.0e7

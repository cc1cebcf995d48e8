# Solve one instance file (runner.instance) within runner.time_limit seconds; writes plan.json.
defaults:
  - base_route
  - _self_
plugin: route

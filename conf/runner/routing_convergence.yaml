# Cost over time of one planner on one generated instance (Fig. 3.5); the sweep draws convergence.png.
defaults:
  - base_routing_convergence
  - _self_
plugin: routing_convergence

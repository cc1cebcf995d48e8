# Seconds to prove optimality on runner.instances generated instances of one size (Fig. 3.4, 3.7, 3.8).
defaults:
  - base_routing_scaling
  - _self_
plugin: routing_scaling

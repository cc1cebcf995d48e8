# A large generated instance, anytime (section 3.3.3); the sweep tabulates gaps over time.
defaults:
  - base_routing_large
  - _self_
plugin: routing_large

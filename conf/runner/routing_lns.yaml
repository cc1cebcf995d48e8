# Pure CP versus LNS on one generated instance (Fig. 3.6); the sweep draws lns_gap.png.
defaults:
  - base_routing_lns
  - _self_
plugin: routing_lns

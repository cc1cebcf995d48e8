# The thesis' search order alone: nearest waste while there is room, else nearest collector.
defaults:
  - base_greedy
  - _self_
plugin: greedy

# Braitenberg vehicle for the E-puck's 8 IR sensors (the schema's default weights, in
# plugins/controllers/braitenberg.py).
defaults:
  - base_braitenberg
  - _self_
plugin: braitenberg

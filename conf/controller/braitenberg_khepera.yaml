# Braitenberg vehicle for the Khepera's IR order (85, 45, 0, 0, -45, -85, 180, 180 deg), at about
# 10 cm/s (the Khepera's motors go up to 1 m/s; outputs are fractions of that).
defaults:
  - base_braitenberg
  - _self_
plugin: braitenberg
weights_left: [0.05, 0.09, 0.13, -0.02, -0.09, -0.05, 0.0, 0.0]
weights_right: [-0.05, -0.09, -0.13, 0.02, 0.09, 0.05, 0.0, 0.0]
bias: [0.1, 0.1]
input_scale: 500.0

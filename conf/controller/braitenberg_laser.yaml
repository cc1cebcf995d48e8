# Braitenberg vehicle on 8 laser sectors (right to left, 22.5 degrees each) turned into closeness by
# runner.preprocess (see conf/experiment/building_braitenberg.yaml), for the Pioneer-2.
defaults:
  - base_braitenberg
  - _self_
plugin: braitenberg
weights_left: [-0.2, -0.5, -0.6, -0.9, -0.3, 0.5, 0.6, 0.3]
weights_right: [0.3, 0.6, 0.5, 0.5, 0.1, -0.6, -0.6, -0.2]
bias: [0.4, 0.4]
input_scale: 1.0

# Braitenberg vehicle on 8 laser beams turned into proximities (runner.preprocess picks the beams
# at -75, -45, -25, -10, 10, 25, 45, 75 deg and maps range to closeness), for the Pioneer-2.
plugin: braitenberg
weights_left: [-0.2, -0.6, -0.5, -0.2, 0.5, 0.5, 0.6, 0.2]
weights_right: [0.2, 0.6, 0.5, 0.6, -0.3, -0.5, -0.6, -0.2]
bias: [0.4, 0.4]
input_scale: 1.0

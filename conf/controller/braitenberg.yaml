# Braitenberg vehicle for the E-puck's 8 IR sensors (weights in plugins/controllers/braitenberg.py).
plugin: braitenberg

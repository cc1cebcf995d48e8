# E-puck: 70 mm body, 53 mm axle, wheels in steps/s within [-1000, 1000] (1000 steps per turn).
# Every number and its source: plugins/robots/hardware.py (thesis Attachment 1, Webots E-puck PROTOs).
# Sensors (schema default): ir (8 IR, 0..4095, ~8 cm), camera (52x39 px landmark detector: colour and
# bearing), odometry (wheel encoders). Optional: robot.sensors.ground={plugin:ground}; any other
# registered sensor: +robot.sensors.NAME={plugin:...}; remove one with robot.sensors.camera=null.
# Enki's +-5 % motor noise: robot.motor_noise=0.05.
defaults:
  - base_epuck
  - _self_
plugin: epuck

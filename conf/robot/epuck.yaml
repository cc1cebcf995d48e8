# E-puck: 70 mm body, 53 mm axle, wheels in steps/s within [-1000, 1000] (1000 steps per turn).
# Every number and its source: plugins/robots/hardware.py (thesis Attachment 1, Webots E-puck PROTOs).
plugin: epuck
motor_noise: 0.0        # Enki models +-5 % uniform motor noise; 0 here, set 0.05 for it
sensors:
  ir: {plugin: ir_proximity}      # 8 IR, 0..4095, ~8 cm (Webots lookup table)
  camera: {plugin: camera}        # 52x39 px landmark detector: colour + bearing, no distance
  odometry: {plugin: odometry}    # wheel encoders, dead reckoning
  ground: null                    # optional: robot.sensors.ground={plugin:ground}

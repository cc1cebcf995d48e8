# Khepera: 70 mm body, 8 IR (6 front, 2 back, ~5 cm), passive light mode, a ground sensor.
# Every number and its source: plugins/robots/hardware.py (thesis 1.3/1.5, Webots Khepera PROTOs, KiKS).
# Sensors (schema default): ir (active mode: 0..1023, linear to 0 at 5 cm), light (passive mode: light
# from bulbs, ~20 cm, occluded by walls), ground (1 inside a floor zone, the home area).
# The team leader's light bulb (thesis 1.5): robot.light_bulb=[0].
defaults:
  - base_khepera
  - _self_
plugin: khepera

# Khepera: 70 mm body, 8 IR (6 front, 2 back, ~5 cm), passive light mode, a ground sensor.
# Every number and its source: plugins/robots/hardware.py (thesis 1.3/1.5, Webots Khepera PROTOs, KiKS).
plugin: khepera
light_bulb: null        # robot indices carrying the light bulb, e.g. [0] for the team leader (thesis 1.5)
sensors:
  ir: {plugin: ir_proximity}      # active mode: 0..1023, linear to 0 at 5 cm
  light: {plugin: light}          # passive mode: light from bulbs, ~20 cm, occluded by walls
  ground: {plugin: ground}        # 1 inside a floor zone (the home area)

# Pioneer-2 with a SICK LMS laser (180 deg, 180 beams, 80 m, 1 cm noise) and wheel encoders.
# Every number and its source: plugins/robots/hardware.py (Webots Pioneer2.proto and SickLms291.proto).
# Sensors (schema default): laser, odometry.
defaults:
  - base_pioneer2
  - _self_
plugin: pioneer2

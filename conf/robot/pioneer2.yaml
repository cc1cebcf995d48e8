# Pioneer-2 with a SICK LMS laser (180 deg, 180 beams, 80 m) and wheel encoders.
# Every number and its source: plugins/robots/hardware.py (Webots Pioneer2.proto and SickLms291.proto).
plugin: pioneer2
sensors:
  laser: {plugin: laser, beams: 180, noise: 0.01}
  odometry: {plugin: odometry}

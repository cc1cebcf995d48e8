# Thesis 1.4.1's obstacle-avoidance fitness (plugins/tasks/obstacle_avoidance.py); every default is the
# schema's: 2 trials from the arena's two start poses, 800 steps, the 8 IR sensors as Table 1.1
# perceptions paired into left/front/right, wheel commands quantised to the 5 valid values.
defaults:
  - base_obstacle_avoidance
  - _self_
plugin: obstacle_avoidance

# Thesis 1.4.1 read by its tables: the wheel levels [-500, -100, 100, 300, 500] that Appendix 2 ("[100,
# 500]") and Table 1.3 print, where its text gives [-500, -100, 200, 300, 500] (task=obstacle_avoidance,
# the default). A variant: embodied experiment=obstacle_avoidance_rbf task=obstacle_avoidance_appendix2
defaults:
  - obstacle_avoidance
  - _self_
postprocess:
  - {plugin: motor_quantise, levels: [-500.0, -100.0, 100.0, 300.0, 500.0]}

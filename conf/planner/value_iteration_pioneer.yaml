# Value iteration (thesis Alg. 6) for the Pioneer-2 in the building (pioneer_building, waste_collection).
defaults:
  - value_iteration
  - _self_
clearance: 0.3      # the Pioneer's radius (0.219 m) plus a margin: Fig. 2.9's side clearance

# Collective homing arena, 80 x 50 cm (thesis section 1.5, Fig. 1.12): three Khepera robots, the
# leader carries a light bulb (robot.light_bulb=[0]), the circular home area is placed at random in
# every trial and is seen by the ground sensor. Its radius (10 cm) is our estimate from the figure.
defaults:
  - base_batched
  - _self_
plugin: ${.engine}
name: collective_arena
start: random          # thesis 1.5: "the starting position of robots was randomly chosen"
clearance: 0.02
arena:
  units: cm
  size: [80, 50]
  zones:
    - {name: home, radius: 10, random: true, floor: true}

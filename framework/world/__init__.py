"""The world: arenas, occupancy grids, the two engines and pictures.

- ``arena``: the arena model and its YAML loader/validator (walls, boxes, cylinders, zones, landmarks,
  lights, start poses, or a ROS map);
- ``grid``: occupancy grids in the ROS map_server format (read and write) and grid <-> arena;
- ``geometry``: an arena's static geometry packed for the kernels (clearance, line of sight);
- ``base``: what both engines share (start poses, zones, light sources, odometers);
- ``batched`` (+ ``kernels``): B episodes of R robots stepped by compiled array kernels;
- ``box2d``: one Box2D world per episode;
- ``render``: arena + trajectory PNGs and episode GIFs.

The engines are registered as ``world`` plugins ``batched`` and ``box2d`` by ``plugins.worlds``.
"""

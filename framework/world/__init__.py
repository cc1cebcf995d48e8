"""The world's core: arenas, occupancy grids, static geometry and what every engine shares.

- ``arena``: the arena model and its YAML loader/validator (walls, boxes, cylinders, zones, landmarks,
  lights, start poses, or a ROS map), and where a ``map:`` is looked for;
- ``grid``: occupancy grids in the ROS map_server format (read and write, every number and the image
  header checked) and grid <-> arena;
- ``geometry``: an arena's static geometry packed as arrays, with the static queries (clearance, line of
  sight, inside a solid) in plain numpy;
- ``base``: ``ArenaWorld``, the part of the ``World`` contract every engine shares (start poses, zones,
  light sources, odometers); an engine adds ``poses``, ``_place``, ``step`` and ``cast_rays``.

Nothing here imports ``plugins``. The engines (``batched`` with its numba kernels, ``box2d``), their
compiled geometry queries, the shipped ROS maps and the pictures are the ``world`` plugin in
``plugins/worlds``.
"""

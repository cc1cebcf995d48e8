# Run a controller on a robot in a world; writes metrics.json and figures/trajectory.png (the schema's
# defaults: 800 steps of 32 ms as in thesis 1.4, one episode of one robot, all sensors as inputs).
#   runner.gif=true                   also figures/episode.gif
#   runner.policy=per_robot           one policy per robot instead of one per episode
#   runner.params=best.npy            the controller's parameters from a file ([n_params] or [policies, n_params])
defaults:
  - base_simulate
  - _self_
plugin: simulate

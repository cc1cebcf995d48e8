# Run a controller on a robot in a world; writes metrics.json and figures/trajectory.png.
plugin: simulate
steps: 800          # thesis 1.4: 800 steps of 32 ms per trial
n_envs: 1
n_robots: 1
inputs: null        # sensors the controller sees (null: all)
preprocess: []
postprocess: []
stop_on_crash: false
figure: true
gif: false          # true: also figures/episode.gif
gif_every: 4

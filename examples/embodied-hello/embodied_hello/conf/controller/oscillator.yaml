# Selected with `controller=oscillator`: OscillatorConfig (stored by the framework as base_oscillator)
# holds every parameter and its default; an option like this one states only what differs.
defaults:
  - base_oscillator
  - _self_

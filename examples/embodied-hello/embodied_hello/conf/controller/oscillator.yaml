# Selected with `controller=oscillator`; parameters checked against OscillatorConfig.
plugin: oscillator
amplitude: 0.8
frequency: 0.5
dt: 0.1

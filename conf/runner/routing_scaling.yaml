plugin: routing_scaling

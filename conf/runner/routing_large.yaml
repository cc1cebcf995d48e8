plugin: routing_large

plugin: routing_lns

plugin: routing_convergence

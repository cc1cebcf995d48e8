plugin: route

# appliance/structured_light

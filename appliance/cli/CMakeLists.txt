# appliance/cli

# appliance/simulator

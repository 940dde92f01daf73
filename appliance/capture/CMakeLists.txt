# appliance/capture

# appliance/io

# appliance/capture/libcamera

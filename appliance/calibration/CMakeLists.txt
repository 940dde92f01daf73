# appliance/calibration

# appliance/capture: the camera interface, frame matching and scan orchestration; backends in libcamera/
# (facebooth::capture_libcamera) and the simulated booth's cameras (in this target, on facebooth::simulator).
add_subdirectory(libcamera)

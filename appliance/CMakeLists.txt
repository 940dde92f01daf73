# appliance: the on-device core and service. core/ is added first by the top level.
add_subdirectory(io)
add_subdirectory(calibration)
add_subdirectory(structured_light)
add_subdirectory(simulator)
add_subdirectory(capture)
add_subdirectory(cli)

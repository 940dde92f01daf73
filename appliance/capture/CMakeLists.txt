# appliance/capture: the camera interface, frame matching, the capture set and scan orchestration.
# Backends: libcamera/ (facebooth::capture_libcamera) and simulated/ (facebooth::capture_simulated, the
# simulated booth's projector and cameras on the mock GPIO chip).
facebooth_library(NAME capture
  SOURCES src/frame_matcher.cpp src/capture_set.cpp src/scan.cpp
  PUBLIC_LINKS facebooth::core facebooth::calibration facebooth::structured_light facebooth::sequencer
               facebooth::board facebooth::gpio nlohmann_json::nlohmann_json
  PRIVATE_LINKS facebooth::io opencv_imgproc opencv_imgcodecs Threads::Threads)
add_subdirectory(libcamera)
add_subdirectory(simulated)

# appliance/capture: the camera interface, frame matching and scan orchestration; backends in libcamera/
# (facebooth::capture_libcamera) and the simulated booth's cameras.
facebooth_library(NAME capture ALGORITHM
  SOURCES src/frame_matcher.cpp
  PUBLIC_LINKS facebooth::core)
add_subdirectory(libcamera)

# facebooth::capture_simulated — the simulated booth's projector and cameras, following the mock GPIO chip.
facebooth_library(NAME capture_simulated
  SOURCES src/simulated_booth.cpp
  PUBLIC_LINKS facebooth::capture facebooth::simulator facebooth::board facebooth::gpio facebooth::structured_light
  PRIVATE_LINKS opencv_imgproc)

# appliance/structured_light: pattern sets and decoding (Eigen/OpenCV core only). Algorithm target.
facebooth_library(NAME structured_light ALGORITHM
  SOURCES src/patterns.cpp src/decode.cpp
  PUBLIC_LINKS facebooth::core opencv_core PRIVATE_LINKS opencv_imgcodecs)

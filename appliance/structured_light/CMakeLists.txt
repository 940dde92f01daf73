# appliance/structured_light: pattern sets (and, later, decoding and triangulation). Algorithm target.
facebooth_library(NAME structured_light ALGORITHM
  SOURCES src/patterns.cpp
  PUBLIC_LINKS facebooth::core opencv_core PRIVATE_LINKS opencv_imgcodecs)

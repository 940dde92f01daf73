# appliance/structured_light: pattern sets and decoding (Eigen/OpenCV core only), and triangulation. See README.md.
facebooth_library(NAME structured_light ALGORITHM
  SOURCES src/patterns.cpp src/decode.cpp src/motion.cpp
  PUBLIC_LINKS facebooth::core opencv_core PRIVATE_LINKS opencv_imgcodecs)

# Triangulation needs the rig model (facebooth::calibration). A separate target so that calibration may link the
# decoder (facebooth::structured_light) without a dependency cycle.
facebooth_library(NAME triangulation ALGORITHM
  SOURCES src/triangulate.cpp
  PUBLIC_LINKS facebooth::structured_light facebooth::calibration Eigen3::Eigen opencv_core)

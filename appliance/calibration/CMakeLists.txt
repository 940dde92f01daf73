# facebooth::calibration — the rig model (projector + cameras, OpenCV lens model) and its rig.json
# file. Algorithm code: Eigen, OpenCV core/calib3d and nlohmann-json only.
facebooth_library(NAME calibration ALGORITHM
  SOURCES src/rig.cpp src/rig_file.cpp
  PUBLIC_LINKS facebooth::core Eigen3::Eigen opencv_core
  PRIVATE_LINKS nlohmann_json::nlohmann_json)

# facebooth::calibration — the rig model (projector + cameras, OpenCV lens model) and its rig.json
# file; chessboard detection, camera calibration, the projector as an inverse camera (local
# homographies) and the camera-projector stereo pose. Algorithm code: Eigen, OpenCV
# core/imgproc/calib3d and nlohmann-json only.
facebooth_library(NAME calibration ALGORITHM
  SOURCES src/rig.cpp src/rig_file.cpp src/chessboard.cpp src/device_calibration.cpp src/projector_corners.cpp
          src/procam_calibration.cpp src/rig_refinement.cpp
  PUBLIC_LINKS facebooth::core Eigen3::Eigen opencv_core
  PRIVATE_LINKS nlohmann_json::nlohmann_json opencv_calib3d opencv_imgproc)

# The rig from chessboard capture folders (reads capture sets: facebooth::capture is defined later, which CMake
# resolves at generation time).
add_subdirectory(captures)

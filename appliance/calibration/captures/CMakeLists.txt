# facebooth::calibration_captures — `facebooth calibrate`'s library: the rig from chessboard capture folders
# (facebooth capture sets or the real Gray-code capture layout). A target of its own because it reads capture sets
# (facebooth::capture, which itself links facebooth::calibration for the rig model).
facebooth_library(NAME calibration_captures
  SOURCES src/capture_calibration.cpp
  PUBLIC_LINKS facebooth::calibration facebooth::capture facebooth::structured_light facebooth::core opencv_core
  PRIVATE_LINKS opencv_calib3d opencv_imgcodecs opencv_imgproc nlohmann_json::nlohmann_json)

# facebooth::core — mesh type, Result/errors, logging, progress. Standard library, Eigen,
# OpenCV core and spdlog only: every other target may depend on it.
facebooth_library(NAME core ALGORITHM
  SOURCES src/mesh.cpp src/result.cpp src/log.cpp
  PUBLIC_LINKS Eigen3::Eigen opencv_core spdlog::spdlog)

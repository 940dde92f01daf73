# appliance/landmarks/extra: the paper's extra points 68-73 estimated from the scan's geometry and texture.
# Algorithm-only: the landmark types, the AABB tree of facebooth::measure, the rig model of facebooth::calibration
# (field of view), Eigen and OpenCV core (cv::Mat texture).
facebooth_library(NAME landmarks_extra ALGORITHM
  SOURCES src/extra_points.cpp
  PUBLIC_LINKS facebooth::landmarks facebooth::core Eigen3::Eigen
  PRIVATE_LINKS facebooth::measure facebooth::calibration opencv_core)

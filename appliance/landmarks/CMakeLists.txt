# appliance/landmarks: the 3D landmarks of a scan and the face frame (see README.md). The core is algorithm-only
# (Eigen, OpenCV core); the dlib detector is the adapter in dlib/; the extra points 68-73 are estimated in extra/.
facebooth_library(NAME landmarks ALGORITHM
  SOURCES src/points.cpp
  PUBLIC_LINKS facebooth::core Eigen3::Eigen)
add_subdirectory(dlib)
add_subdirectory(extra)

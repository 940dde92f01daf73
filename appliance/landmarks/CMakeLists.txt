# appliance/landmarks: the 3D landmarks of a scan and the face frame (see README.md). The core is algorithm-only
# (Eigen, OpenCV core); the dlib detector is the adapter in dlib/; the extra points 68-73 are estimated in extra/.
facebooth_library(NAME landmarks ALGORITHM
  SOURCES src/points.cpp src/face_frame.cpp src/lifting.cpp src/manual.cpp src/landmarks_json.cpp
          src/find_landmarks.cpp
  PUBLIC_LINKS facebooth::core facebooth::calibration facebooth::measure Eigen3::Eigen opencv_core
  PRIVATE_LINKS nlohmann_json::nlohmann_json)
add_subdirectory(dlib)
add_subdirectory(extra)

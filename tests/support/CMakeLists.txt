# tests/support: fixtures shared by the unit tests of several modules (regions, edit): real faces with landmarks,
# loaded without dlib or rendering so that a unit test runs on a real face in well under a second.
facebooth_library(NAME test_support
  SOURCES src/face_fixture.cpp src/subdivide.cpp
  PUBLIC_LINKS facebooth::core facebooth::landmarks Eigen3::Eigen
  PRIVATE_LINKS facebooth::landmarks_extra facebooth::io)
target_compile_definitions(facebooth_test_support PRIVATE FACEBOOTH_DATA_DIR="${FACEBOOTH_DATA_DIR}")

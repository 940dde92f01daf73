# appliance/edit: the controls (sliders), the paper's operators as linear fields, the non-destructive edit list and
# the editing engine that composes them through one Laplacian solve (see README.md). Algorithm-only.
facebooth_library(NAME edit ALGORITHM
  SOURCES src/controls.cpp src/edit_list.cpp src/operators.cpp src/editor.cpp
  PUBLIC_LINKS facebooth::core facebooth::landmarks facebooth::regions facebooth::deform Eigen3::Eigen
  PRIVATE_LINKS nlohmann_json::nlohmann_json)

# facebooth::texture — the texture atlas of a mesh from the cameras' white-light frames (visibility by
# an own z-buffer, view-angle and edge-feathered blending, per-view exposure gains). Algorithm code:
# Eigen and OpenCV core/imgproc only. See README.md.
facebooth_library(NAME texture ALGORITHM
  SOURCES src/texture_atlas.cpp src/view_raster.cpp
  PUBLIC_LINKS facebooth::core facebooth::calibration Eigen3::Eigen opencv_core
  PRIVATE_LINKS opencv_imgproc)

# Development tool (not installed, not built by default: `ninja texture_eval`): texture a capture set's true mesh
# and write the atlas, renders from
# each camera and the accuracy/seam figures of README.md.
add_executable(texture_eval EXCLUDE_FROM_ALL tools/texture_eval.cpp)
target_link_libraries(texture_eval PRIVATE facebooth::texture facebooth::io CLI11::CLI11 opencv_imgproc)
target_include_directories(texture_eval PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
facebooth_target_defaults(texture_eval)

# appliance/measure: surface distances between meshes (AABB tree, closest points, ray casts) and the scan-vs-reference
# comparison. Standard library, Eigen and OpenCV core (for cv::parallel_for_) only. See README.md.
facebooth_library(NAME measure ALGORITHM
  SOURCES src/closest_point.cpp src/surface_comparison.cpp
  PUBLIC_LINKS facebooth::core Eigen3::Eigen PRIVATE_LINKS opencv_core)

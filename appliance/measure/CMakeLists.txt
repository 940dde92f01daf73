# appliance/measure: surface distances between meshes (AABB tree, closest points, ray casts) and the scan-vs-reference
# comparison. Standard library, Eigen and OpenCV core (for cv::parallel_for_) only. See README.md.
facebooth_library(NAME measure ALGORITHM
  SOURCES src/closest_point.cpp src/surface_comparison.cpp
  PUBLIC_LINKS facebooth::core Eigen3::Eigen PRIVATE_LINKS opencv_core)

# facebooth::measure_face (issue 6): what an edit changed and the face's anthropometry — the along-surface distance
# (plane-cut path), the region figures (area, prism volume, displacements), the displacement heat map and colour bar,
# and the measurement table from the landmarks. Standard library, Eigen, OpenCV core/imgproc (cv::putText).
facebooth_library(NAME measure_face ALGORITHM
  SOURCES src/geodesic.cpp src/region_figures.cpp src/heat_map.cpp src/anthropometry.cpp
  PUBLIC_LINKS facebooth::measure facebooth::landmarks facebooth::core Eigen3::Eigen opencv_core
  PRIVATE_LINKS opencv_imgproc)

# appliance/fusion: registration of the per-camera point clouds (point-to-plane ICP) and their fusion into one
# clean manifold surface (sparse signed distance volume + marching cubes + cleanup). See README.md.
facebooth_library(NAME fusion ALGORITHM
  SOURCES src/registration.cpp src/normals.cpp src/surface.cpp src/marching_cubes.cpp src/mesh_cleanup.cpp
  PUBLIC_LINKS facebooth::triangulation facebooth::core Eigen3::Eigen opencv_core
  PRIVATE_LINKS nanoflann::nanoflann)

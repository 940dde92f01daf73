# appliance/render: off-screen pictures of meshes (OSMesa: software OpenGL, no display) and overlays. An adapter (it
# links OSMesa); the algorithm targets never depend on it. See README.md.
facebooth_library(NAME render
  SOURCES src/render.cpp src/overlay.cpp
  PUBLIC_LINKS facebooth::core facebooth::calibration opencv_core
  PRIVATE_LINKS PkgConfig::OSMESA opencv_imgproc)

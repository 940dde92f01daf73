# facebooth::io — mesh and image files. An adapter target: it links VTK (STL reader and writer)
# and TinyGLTF, so algorithm targets must never link it; they take a facebooth::Mesh.
facebooth_library(NAME io
  SOURCES
    src/atomic_file.cpp
    src/image_io.cpp
    src/mesh_io.cpp
    src/mesh_cleanup.cpp
    src/units.cpp
    src/ply.cpp
    src/obj.cpp
    src/vtk_formats.cpp
    src/vtk_legacy.cpp
    src/gltf.cpp
    src/uv_split.cpp
  PUBLIC_LINKS facebooth::core opencv_core
  PRIVATE_LINKS opencv_imgproc opencv_imgcodecs TinyGLTF::TinyGLTF PkgConfig::STB
                VTK::CommonCore VTK::CommonDataModel VTK::IOGeometry)

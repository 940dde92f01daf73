# appliance/regions: the paper's section-3 region selection (deformation core + smooth transition per facial part) in
# the face frame, with the paper's constants in a preset (presets/paper.json, compiled in). Algorithm-only.
set(regions_preset ${CMAKE_CURRENT_SOURCE_DIR}/presets/paper.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${regions_preset})
file(READ ${regions_preset} FACEBOOTH_PAPER_PRESET_JSON)
configure_file(src/paper_preset.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/paper_preset.cpp @ONLY)
facebooth_library(NAME regions ALGORITHM
  SOURCES src/preset.cpp ${CMAKE_CURRENT_BINARY_DIR}/paper_preset.cpp src/face_context.cpp src/selection.cpp
          src/eyes.cpp src/nose.cpp src/mouth.cpp src/forehead.cpp src/face_parts.cpp src/regions.cpp
  PUBLIC_LINKS facebooth::core facebooth::landmarks Eigen3::Eigen
  PRIVATE_LINKS facebooth::landmarks_extra nlohmann_json::nlohmann_json)

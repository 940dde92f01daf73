# appliance/reconstruct: the reconstruction pipeline (capture set -> textured scan) and the scan folder. See README.md.
# Not an algorithm target itself (it reads and writes folders through facebooth::io), but every stage it runs is one.
facebooth_library(NAME reconstruct
  SOURCES src/reconstruct.cpp src/scan_folder.cpp src/landmark_stage.cpp
  PUBLIC_LINKS facebooth::capture facebooth::triangulation facebooth::fusion facebooth::texture facebooth::core
               facebooth::landmarks facebooth::landmarks_extra
               nlohmann_json::nlohmann_json
  PRIVATE_LINKS facebooth::io opencv_core)

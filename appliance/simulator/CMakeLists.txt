# facebooth::simulator — the simulated booth: default rig, scene placement, the renderer (an
# adapter: it links Embree for ray casting, so it is not an ALGORITHM target).
facebooth_library(NAME simulator
  SOURCES src/default_rig.cpp src/sim_params.cpp src/placement.cpp src/booth_renderer.cpp src/ray_caster.cpp
          src/chessboard_scene.cpp
  PUBLIC_LINKS facebooth::calibration facebooth::core Eigen3::Eigen opencv_core
  PRIVATE_LINKS embree opencv_imgproc nlohmann_json::nlohmann_json)

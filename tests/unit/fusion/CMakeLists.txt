# tests/unit/fusion: ICP recoveries, analytic sphere/plane fusion, marching cubes topology, hole filling, bad input.
facebooth_test(NAME fusion_test SOURCES fusion_test.cpp
  LINKS facebooth::fusion nanoflann::nanoflann GTest::gtest_main LABELS unit)

# Development measurement on a capture set folder (not a test: the capture sets live outside the repository;
# not built by default):
#   fusion_eval /work/tmp/cap/lee  -> per-stage times and the fused mesh against truth/mesh.ply.
add_executable(fusion_eval EXCLUDE_FROM_ALL fusion_eval.cpp)  # ninja fusion_eval
target_link_libraries(fusion_eval PRIVATE facebooth::fusion facebooth::capture facebooth::io facebooth::measure
  nanoflann::nanoflann)
facebooth_target_defaults(fusion_eval)

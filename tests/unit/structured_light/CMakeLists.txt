facebooth_test(NAME structured_light_test SOURCES patterns_test.cpp decode_test.cpp motion_test.cpp
  LINKS facebooth::structured_light opencv_imgcodecs opencv_imgproc GTest::gtest_main LABELS unit)
# Against the simulated booth's ground truth and analytic scenes (links the simulator: test only).
facebooth_test(NAME structured_light_sim_test SOURCES structured_light_sim_test.cpp
  LINKS facebooth::triangulation facebooth::simulator GTest::gtest_main LABELS unit)

# Development measurement on a capture set folder (not a test; not built by default: `ninja decode_eval`):
#   decode_eval /work/tmp/cap/fran360 --out SCAN [--min-modulation GL ...] -> per-camera decode statistics + SCAN.
add_executable(decode_eval EXCLUDE_FROM_ALL decode_eval.cpp)
target_link_libraries(decode_eval PRIVATE facebooth::reconstruct facebooth::capture CLI11::CLI11)
facebooth_target_defaults(decode_eval)
#   decode_stats /work/tmp/cap/fran360 [thresholds] -> decode status at the frontal face of the capture's truth mesh.
add_executable(decode_stats EXCLUDE_FROM_ALL decode_stats.cpp)
target_link_libraries(decode_stats PRIVATE facebooth::structured_light facebooth::calibration facebooth::capture
  facebooth::io CLI11::CLI11)
facebooth_target_defaults(decode_stats)
# The motion check on the simulated booth: a still and a moving head per seed (half resolution, ~30 s: slow).
facebooth_test(NAME structured_light_motion_sim_test SOURCES motion_sim_test.cpp
  LINKS facebooth::structured_light facebooth::simulator facebooth::io GTest::gtest_main LABELS unit slow)

# tests/unit/calibration
facebooth_test(NAME calibration_test SOURCES calibration_test.cpp procam_test.cpp rig_refinement_test.cpp
  LINKS facebooth::calibration facebooth::calibration_captures facebooth::simulator opencv_calib3d opencv_imgproc
        GTest::gtest_main LABELS unit)
facebooth_test(NAME calibration_real_test SOURCES real_captures_test.cpp
  LINKS facebooth::calibration facebooth::structured_light opencv_imgcodecs opencv_calib3d opencv_imgproc GTest::gtest_main LABELS unit)
facebooth_test(NAME calibration_captures_test SOURCES capture_calibration_test.cpp
  LINKS facebooth::calibration_captures facebooth::simulator opencv_imgproc GTest::gtest_main LABELS unit
  ARGS --gtest_filter=-SimulatedCaptureCalibration.*)
# The same binary's SimulatedCaptureCalibration reads the integration fixture calibration_half (3 half-resolution
# poses rendered by `facebooth simulate-calibration`): registered in tests/integration/calibrate.cmake.

# calibration_eval SIM_CALIBRATION_DIR: what limits the simulated calibration (observations against the truth, rig
# errors pairwise / joint / k3 free / ideal observations). A development tool: `ninja calibration_eval`.
add_executable(calibration_eval EXCLUDE_FROM_ALL calibration_eval.cpp)
target_link_libraries(calibration_eval PRIVATE facebooth::calibration_captures facebooth::capture
                      nlohmann_json::nlohmann_json)
facebooth_target_defaults(calibration_eval)

# tests/unit/calibration
facebooth_test(NAME calibration_test SOURCES calibration_test.cpp procam_test.cpp rig_refinement_test.cpp
  LINKS facebooth::calibration facebooth::calibration_captures facebooth::simulator opencv_calib3d opencv_imgproc
        GTest::gtest_main LABELS unit)
facebooth_test(NAME calibration_real_test SOURCES real_captures_test.cpp
  LINKS facebooth::calibration facebooth::structured_light opencv_imgcodecs opencv_calib3d opencv_imgproc GTest::gtest_main LABELS unit)
facebooth_test(NAME calibration_captures_test SOURCES capture_calibration_test.cpp
  LINKS facebooth::calibration_captures facebooth::simulator opencv_imgproc GTest::gtest_main LABELS unit
  ARGS --gtest_filter=-SimulatedCaptureCalibration.*)
# The same binary's simulated three-camera set (4 poses rendered at half resolution: ~40 s of CPU).
add_test(NAME calibration_captures_sim_test COMMAND calibration_captures_test
         --gtest_filter=SimulatedCaptureCalibration.*)
set_tests_properties(calibration_captures_sim_test PROPERTIES LABELS "unit;slow" TIMEOUT 600)

# calibration_eval SIM_CALIBRATION_DIR: what limits the simulated calibration (observations against the truth, rig
# errors pairwise / joint / k3 free / ideal observations). A development tool: `ninja calibration_eval`.
add_executable(calibration_eval EXCLUDE_FROM_ALL calibration_eval.cpp)
target_link_libraries(calibration_eval PRIVATE facebooth::calibration_captures facebooth::capture
                      nlohmann_json::nlohmann_json)
facebooth_target_defaults(calibration_eval)

# tests/unit/calibration
facebooth_test(NAME calibration_test SOURCES calibration_test.cpp procam_test.cpp
  LINKS facebooth::calibration opencv_calib3d opencv_imgproc GTest::gtest_main LABELS unit)
facebooth_test(NAME calibration_real_test SOURCES real_captures_test.cpp
  LINKS facebooth::calibration facebooth::structured_light opencv_imgcodecs opencv_calib3d opencv_imgproc GTest::gtest_main LABELS unit)
facebooth_test(NAME calibration_sim_test SOURCES simulated_booth_test.cpp
  LINKS facebooth::calibration facebooth::calibration_captures facebooth::structured_light facebooth::simulator
        opencv_calib3d opencv_imgproc GTest::gtest_main LABELS unit slow)
facebooth_test(NAME calibration_captures_test SOURCES capture_calibration_test.cpp
  LINKS facebooth::calibration_captures facebooth::simulator opencv_imgproc GTest::gtest_main LABELS unit
  ARGS --gtest_filter=-SimulatedCaptureCalibration.*)
# The same binary's simulated three-camera set (4 poses rendered at half resolution: ~40 s of CPU).
add_test(NAME calibration_captures_sim_test COMMAND calibration_captures_test
         --gtest_filter=SimulatedCaptureCalibration.*)
set_tests_properties(calibration_captures_sim_test PROPERTIES LABELS "unit;slow" TIMEOUT 600)

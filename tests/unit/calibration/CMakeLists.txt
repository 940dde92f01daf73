# tests/unit/calibration
facebooth_test(NAME calibration_test SOURCES calibration_test.cpp procam_test.cpp
  LINKS facebooth::calibration opencv_calib3d opencv_imgproc GTest::gtest_main LABELS unit)
facebooth_test(NAME calibration_real_test SOURCES real_captures_test.cpp
  LINKS facebooth::calibration facebooth::structured_light opencv_imgcodecs opencv_calib3d opencv_imgproc GTest::gtest_main LABELS unit)
facebooth_test(NAME calibration_sim_test SOURCES simulated_booth_test.cpp
  LINKS facebooth::calibration facebooth::structured_light facebooth::simulator opencv_calib3d opencv_imgproc
        GTest::gtest_main LABELS unit slow)

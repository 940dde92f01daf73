# tests/unit/calibration
facebooth_test(NAME calibration_test SOURCES calibration_test.cpp procam_test.cpp
  LINKS facebooth::calibration opencv_calib3d opencv_imgproc GTest::gtest_main LABELS unit)

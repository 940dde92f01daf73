# tests/unit/simulator
facebooth_test(NAME simulator_test SOURCES simulator_test.cpp
  LINKS facebooth::simulator opencv_imgcodecs opencv_imgproc GTest::gtest_main LABELS unit)
facebooth_test(NAME simulator_scan_test SOURCES simulator_scan_test.cpp
  LINKS facebooth::simulator opencv_imgcodecs opencv_imgproc GTest::gtest_main LABELS unit slow)

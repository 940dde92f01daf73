facebooth_test(NAME structured_light_test SOURCES patterns_test.cpp decode_test.cpp
  LINKS facebooth::structured_light opencv_imgcodecs opencv_imgproc GTest::gtest_main LABELS unit)
# Against the simulated booth's ground truth and analytic scenes (links the simulator: test only).
facebooth_test(NAME structured_light_sim_test SOURCES structured_light_sim_test.cpp
  LINKS facebooth::triangulation facebooth::simulator GTest::gtest_main LABELS unit)

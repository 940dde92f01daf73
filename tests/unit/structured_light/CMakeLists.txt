facebooth_test(NAME structured_light_test SOURCES patterns_test.cpp decode_test.cpp
  LINKS facebooth::structured_light opencv_imgcodecs opencv_imgproc GTest::gtest_main LABELS unit)

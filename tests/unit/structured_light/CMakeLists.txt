facebooth_test(NAME structured_light_test SOURCES patterns_test.cpp
  LINKS facebooth::structured_light opencv_imgcodecs GTest::gtest_main LABELS unit)

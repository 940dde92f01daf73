facebooth_test(NAME capture_test SOURCES frame_matcher_test.cpp capture_set_test.cpp
  LINKS facebooth::capture GTest::gtest_main LABELS unit)

facebooth_test(NAME capture_simulated_test SOURCES capture_simulated_test.cpp
  LINKS facebooth::capture_simulated GTest::gtest_main LABELS unit)

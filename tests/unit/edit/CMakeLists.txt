facebooth_test(NAME edit_test SOURCES edit_test.cpp
  LINKS facebooth::edit facebooth::measure_face facebooth::test_support facebooth::reconstruct GTest::gtest LABELS unit TIMEOUT 600)

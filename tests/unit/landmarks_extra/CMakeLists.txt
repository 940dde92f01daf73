# tests/unit/landmarks_extra: the extra points 68-73 on synthetic shapes and the ICT head.
facebooth_test(NAME landmarks_extra_test SOURCES landmarks_extra_test.cpp
  LINKS facebooth::landmarks_extra facebooth::calibration facebooth::measure facebooth::io GTest::gtest_main LABELS unit)

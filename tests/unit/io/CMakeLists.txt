# tests/unit/io: real scans load, write→read round trips, one test per bad-file case, atomic writes.
facebooth_test(NAME io_test SOURCES io_test.cpp
  LINKS facebooth::io opencv_imgcodecs opencv_imgproc GTest::gtest_main
  LABELS unit)

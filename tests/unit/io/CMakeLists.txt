# tests/unit/io: real scans load, write→read round trips, one test per bad-file case, atomic writes.
facebooth_test(NAME io_test SOURCES io_test.cpp
  LINKS facebooth::io opencv_imgcodecs opencv_imgproc GTest::gtest_main
        VTK::CommonCore VTK::CommonDataModel VTK::IOLegacy  # reference .vtk files written by VTK itself
  LABELS unit)

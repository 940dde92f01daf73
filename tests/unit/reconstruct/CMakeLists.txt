# tests/unit/reconstruct: the pipeline on half-resolution renders of the simulated booth (~1 min: slow).
facebooth_test(NAME reconstruct_test SOURCES reconstruct_test.cpp
  LINKS facebooth::reconstruct facebooth::landmarks_dlib facebooth::measure facebooth::simulator facebooth::io GTest::gtest_main
  LABELS unit slow)

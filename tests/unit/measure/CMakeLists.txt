# tests/unit/measure: closest points and ray casts against brute force, the comparison on analytic scenes with exact
# answers, and on the Lee Perry-Smith scan seated by the simulator (the simulator and io are linked by the test only).
facebooth_test(NAME measure_test SOURCES measure_test.cpp
  LINKS facebooth::measure facebooth::simulator facebooth::io GTest::gtest_main LABELS unit)
# measure_face on analytic shapes with exact answers (prism volumes, plane-cut paths, angles, heat map, colour bar).
facebooth_test(NAME measure_face_test SOURCES measure_face_test.cpp
  LINKS facebooth::measure_face GTest::gtest_main LABELS unit)
# measure_face on the ICT FaceKit head (tests/support's fixture): the table valid and in adult ranges, edits.
facebooth_test(NAME measure_face_ict_test SOURCES measure_face_ict_test.cpp
  LINKS facebooth::measure_face facebooth::test_support GTest::gtest_main LABELS unit)

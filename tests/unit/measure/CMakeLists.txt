# tests/unit/measure: closest points and ray casts against brute force, the comparison on analytic scenes with exact
# answers, and on the Lee Perry-Smith scan seated by the simulator (the simulator and io are linked by the test only).
facebooth_test(NAME measure_test SOURCES measure_test.cpp
  LINKS facebooth::measure facebooth::simulator facebooth::io GTest::gtest_main LABELS unit)

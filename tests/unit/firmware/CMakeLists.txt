# firmware unit tests: mock chip, gpiod backend error paths, board files, scan timing, schedule(),
# jitter/report JSON. (The hardware-in-the-loop suite is in tests/hil.)
facebooth_test(NAME firmware_test SOURCES firmware_test.cpp
  LINKS facebooth::sequencer facebooth::gpio_gpiod GTest::gtest_main LABELS unit)

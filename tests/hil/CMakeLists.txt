# tests/hil — firmware tests.
#   hil_mock_test    the HIL suite (hil_suite.cpp) on the MockChip backend and the shipped
#                    mock board file.
#   hil_gpiod_test   the same suite on a real gpiochip via libgpiod; exits 77 (skipped) when
#                    there is no chip to test on (see firmware/README.md, gpio-sim recipe).
facebooth_test(NAME hil_mock_test SOURCES hil_suite.cpp hil_mock_test.cpp
  LINKS facebooth::sequencer GTest::gtest_main Threads::Threads LABELS hil TIMEOUT 120)
facebooth_test(NAME hil_gpiod_test SOURCES hil_suite.cpp hil_gpiod_test.cpp
  LINKS facebooth::sequencer facebooth::gpio_gpiod GTest::gtest Threads::Threads LABELS hil TIMEOUT 120)

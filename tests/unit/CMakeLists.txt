# Unit tests, one executable per module.
facebooth_test(NAME core_test SOURCES core/core_test.cpp LINKS facebooth::core GTest::gtest_main LABELS unit)

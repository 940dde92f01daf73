# Unit tests, one executable per module (each module's folder adds its own).
facebooth_test(NAME core_test SOURCES core/core_test.cpp LINKS facebooth::core GTest::gtest_main LABELS unit)
add_subdirectory(io)
add_subdirectory(calibration)
add_subdirectory(structured_light)
add_subdirectory(simulator)
add_subdirectory(capture)
add_subdirectory(capture_libcamera)
add_subdirectory(cli)

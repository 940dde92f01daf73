# tests/unit/capture_libcamera: the libcamera backend's hardware-free pieces and its no-camera behaviour
# (unit), and one grab per camera where cameras are present (hil; exits 77 = skipped when none are).
# The unit test also reaches the backend's private headers (format map, buffer mapping).
facebooth_test(NAME capture_libcamera_test SOURCES capture_libcamera_test.cpp
  LINKS facebooth::capture_libcamera PkgConfig::LIBCAMERA GTest::gtest_main LABELS unit)
target_include_directories(capture_libcamera_test PRIVATE ${PROJECT_SOURCE_DIR}/appliance/capture/libcamera/src)

facebooth_test(NAME capture_libcamera_hw_test SOURCES capture_libcamera_hw_test.cpp
  LINKS facebooth::capture_libcamera GTest::gtest LABELS hil)

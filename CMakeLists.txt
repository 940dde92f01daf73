cmake_minimum_required(VERSION 3.25)
project(facebooth VERSION 0.1.0 DESCRIPTION "3D face scanning and aesthetic-simulation booth" LANGUAGES C CXX)

option(FACEBOOTH_BUILD_TESTS "Build the unit, HIL and integration tests" ON)
option(FACEBOOTH_BUILD_BENCHMARKS "Build the benchmarks in tests/bench" ON)
option(FACEBOOTH_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
set(FACEBOOTH_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Real test data (face scans, photos, structured-light captures) read by tests and the demo")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(FaceboothTargets)      # facebooth_library(), facebooth_test(), link-rule check
include(FaceboothDependencies) # every find_package in one place

add_subdirectory(appliance/core)
add_subdirectory(firmware)
add_subdirectory(appliance)

if(FACEBOOTH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# The dependency direction, enforced: algorithm and hardware-interface targets never reach an
# adapter's library, however indirectly (see README, "Architecture").
 
facebooth_check_link_rules()

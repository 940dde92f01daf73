# The facebooth command line (the CLI's main is the error boundary: typed exceptions and Result errors end there).
add_executable(facebooth src/main.cpp src/simulate.cpp src/hardware.cpp
                         src/calibrate.cpp src/reconstruct.cpp src/compare.cpp src/common.cpp
                         src/landmarks.cpp src/landmark_picture.cpp src/regions.cpp)
target_link_libraries(facebooth PRIVATE facebooth::capture_simulated facebooth::capture facebooth::simulator
                                        facebooth::io facebooth::sequencer facebooth::capture_libcamera facebooth::gpio_gpiod facebooth::structured_light CLI11::CLI11)
target_compile_definitions(facebooth PRIVATE FACEBOOTH_VERSION="${PROJECT_VERSION}"
                                             FACEBOOTH_DEFAULT_DATA_DIR="${FACEBOOTH_DATA_DIR}")
facebooth_target_defaults(facebooth)
facebooth_driver_optimization(facebooth)  # cmake/FaceboothTargets.cmake: -O1, the work is in the libraries
# One line per command module (added with the module's target):
target_link_libraries(facebooth PRIVATE facebooth::calibration_captures)
target_link_libraries(facebooth PRIVATE facebooth::reconstruct)
target_link_libraries(facebooth PRIVATE facebooth::measure)
target_link_libraries(facebooth PRIVATE facebooth::landmarks_dlib facebooth::render opencv_imgproc)
target_link_libraries(facebooth PRIVATE facebooth::regions)
target_sources(facebooth PRIVATE src/face_views.cpp)  # picture cameras in the face frame (landmark, region, edit pictures)
target_sources(facebooth PRIVATE src/edit.cpp)
target_link_libraries(facebooth PRIVATE facebooth::edit)
target_sources(facebooth PRIVATE src/measure.cpp)  # facebooth measure (issue 6)
target_sources(facebooth PRIVATE src/measure_spread.cpp)  # facebooth measure-spread: the +/- of measure and report
target_link_libraries(facebooth PRIVATE facebooth::measure_face)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)  # the report PDF and its PNG pages (libcairo2-dev)
target_sources(facebooth PRIVATE src/report.cpp)  # facebooth report (issue 6)
target_link_libraries(facebooth PRIVATE PkgConfig::CAIRO)

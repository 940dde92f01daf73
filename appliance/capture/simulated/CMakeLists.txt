# facebooth::capture_simulated — the simulated booth's projector and cameras, following the mock GPIO chip.
# Its board is firmware/board/boards/mock.json, built in (one source of truth for the mock wiring).
set(mock_board ${PROJECT_SOURCE_DIR}/firmware/board/boards/mock.json)
file(READ ${mock_board} MOCK_BOARD_JSON)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${mock_board})
configure_file(mock_board.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/mock_board.hpp @ONLY)
facebooth_library(NAME capture_simulated
  SOURCES src/simulated_booth.cpp
  PUBLIC_LINKS facebooth::capture facebooth::simulator facebooth::board facebooth::gpio facebooth::structured_light
  PRIVATE_LINKS opencv_imgproc)
target_include_directories(facebooth_capture_simulated PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

# facebooth::gpio — the output-line interface and the mock chip (no libgpiod here, so the
# sequencer, the simulated booth and the tests build everywhere). The libgpiod backend is gpiod/.
facebooth_library(NAME gpio ALGORITHM
  SOURCES src/line.cpp src/mock_chip.cpp
  PUBLIC_LINKS facebooth::core)

add_subdirectory(gpiod)

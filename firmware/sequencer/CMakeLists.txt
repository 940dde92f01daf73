# facebooth::sequencer — the timing of one scan as data (ScanTiming, schedule()) and the
# Sequencer that plays it on GPIO lines. Backend-agnostic: links the gpio interface only.
facebooth_library(NAME sequencer ALGORITHM
  SOURCES src/scan_timing.cpp src/schedule.cpp src/sequencer.cpp src/report_json.cpp
  PUBLIC_LINKS facebooth::board facebooth::gpio facebooth::core nlohmann_json::nlohmann_json
  PRIVATE_LINKS Threads::Threads)

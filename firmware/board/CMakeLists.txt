# facebooth::board — board files (which GPIO line plays which role) and the strict JSON reader
# the firmware config files share. Example boards in boards/, udev rule in udev/.
facebooth_library(NAME board ALGORITHM
  SOURCES src/json_reader.cpp src/board_config.cpp
  PUBLIC_LINKS facebooth::gpio nlohmann_json::nlohmann_json)

# facebooth::gpio_gpiod — the libgpiod v1 backend of facebooth::gpio (adapter target).
facebooth_library(NAME gpio_gpiod
  SOURCES src/gpiod_backend.cpp
  PUBLIC_LINKS facebooth::gpio
  PRIVATE_LINKS PkgConfig::GPIOD)

# appliance/capture/libcamera: facebooth::capture_libcamera, the real camera backend (libcamera 0.0.3).
# Public headers (include/) never include libcamera; the libcamera-facing code is private (src/).
facebooth_library(NAME capture_libcamera
  SOURCES
    src/raw_unpack.cpp
    src/frame_queue.cpp
    src/trigger_mode.cpp
    src/sensor_clock.cpp
    src/camera_location.cpp
    src/format_map.cpp
    src/mapped_buffer.cpp
    src/libcamera_camera.cpp
    src/provider.cpp
  PUBLIC_LINKS facebooth::capture
  PRIVATE_LINKS PkgConfig::LIBCAMERA Threads::Threads)

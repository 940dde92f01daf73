# tests/unit/capture_libcamera

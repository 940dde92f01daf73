# Integration tests of `facebooth calibrate` (included by CMakeLists.txt).

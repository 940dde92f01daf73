# Integration tests of `facebooth compare` (included by CMakeLists.txt).

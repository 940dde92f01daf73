# Integration tests of `facebooth reconstruct` (included by CMakeLists.txt).

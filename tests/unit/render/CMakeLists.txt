# tests/unit/render: OSMesa renderings of analytic scenes against their exact projections and depths.
facebooth_test(NAME render_test SOURCES render_test.cpp
  LINKS facebooth::render opencv_imgproc GTest::gtest_main LABELS unit)

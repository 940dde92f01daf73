# tests/unit/texture: analytic scenes (sphere, occluding plates) rendered by ray casting in the test.
facebooth_test(NAME texture_test SOURCES texture_test.cpp
  LINKS facebooth::texture GTest::gtest_main LABELS unit)

# tests/unit/regions: every part on the ICT head (tests/support), its invariants, scaling, mirroring, bad landmarks,
# the preset.
facebooth_test(NAME regions_test SOURCES regions_test.cpp
  LINKS facebooth::regions facebooth::test_support GTest::gtest_main LABELS unit)

# tests/unit/deform: the deformer on procedural meshes (grid, sphere patch): fixed rows bit-identical, identity at
# zero, linearity, harmonic vs biharmonic seams, singular and bad partitions, the factorization cache; the quality
# checks on hand-made cases.
facebooth_test(NAME deform_test SOURCES deform_test.cpp LINKS facebooth::deform GTest::gtest_main LABELS unit)

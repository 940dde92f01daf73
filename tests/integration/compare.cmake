# Integration tests of `facebooth compare` (included by CMakeLists.txt).
# A shared scan against itself: seated in the booth (--seat, units recognised), every distance is 0 and the whole
# visible face is covered.
set(compare_face ${FACEBOOTH_DATA_DIR}/scans/mediapipe_canonical/canonical_face_model.obj)
add_test(NAME compare_scan_with_itself
         COMMAND facebooth -q compare --reference ${compare_face} --scan ${compare_face} --reference-scale auto
                 --scan-scale auto --seat --json)
set_tests_properties(compare_scan_with_itself PROPERTIES LABELS "integration;cli"
  PASS_REGULAR_EXPRESSION "\"completeness\": 1\\.0,.*\"max_mm\": 0\\.0,.*\"rms_mm\": 0\\.0,"
  FAIL_REGULAR_EXPRESSION "error")
# The same over the whole mesh, as a table.
add_test(NAME compare_table_all
         COMMAND facebooth -q compare --reference ${compare_face} --scan ${compare_face} --reference-scale auto
                 --scan-scale auto --seat --region all)
set_tests_properties(compare_table_all PROPERTIES LABELS "integration;cli"
  PASS_REGULAR_EXPRESSION "rms  0\\.0000 mm.*completeness 100\\.00 %" FAIL_REGULAR_EXPRESSION "error")

# Bad input: a clear message naming the problem, a non-zero exit.
expect_cli_failure(NAME compare_rejects_a_missing_file REGEX "does not exist|File does not exist"
  ARGS compare --reference /nonexistent/truth.ply --scan ${compare_face})
expect_cli_failure(NAME compare_rejects_a_non_mesh REGEX "facebooth compare: error: .*not_a_mesh.ply"
  ARGS compare --reference ${compare_face} --scan ${CMAKE_CURRENT_BINARY_DIR}/not_a_mesh.ply)
expect_cli_failure(NAME compare_rejects_a_bad_region REGEX "facebooth compare: error: unknown comparison region 'nose'"
  ARGS compare --reference ${compare_face} --scan ${compare_face} --region nose)
# A mesh in its own frame without --seat: no face in front of the centre camera, said so.
expect_cli_failure(NAME compare_needs_the_rig_frame REGEX "facebooth compare: error: reference mesh: .*rig frame"
  ARGS compare --reference ${compare_face} --scan ${compare_face} --reference-scale auto --scan-scale auto)

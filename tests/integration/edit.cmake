# Integration tests of the editing engine (included by CMakeLists.txt) on every shared scan's reconstruction (the
# scan_<name> fixtures of reconstruct.cmake and the demo's Lee scan): edit_test on the reconstructed scans (every
# control available from the scan's landmarks.json, the identity bit for bit, the response basis equal to a direct
# solve, the bad-input cases, and the per-slider invariants: fixed vertices bit-identical, monotone, back to 0 exact,
# no fold at the range ends, the border dihedral change at a third of the range; and issue 6's measurements of every
# slider: region figures, heat map, the table after the edit), and `facebooth edit` / `controls`
# as a user runs them: the edited mesh keeps the topology, edits.json re-applies to the same mesh byte for byte, bad
# input is refused with nothing written. The seam limit is the issue's 5° on every scan (worst 4.5°, fran360's
# forehead vertical; appliance/edit/README.md "Measured"), and no range end folds.
set(edit_scan_tests "Controls*:EditList*:Editor.EveryControlIsAvailableOnARealFace:Editor.IdentityAtZeroIsBitExact:Editor.ResponseBasisEqualsADirectSolve:Editor.NoFaceFrameIsAClearError:Editor.EverySliderKeepsTheInvariants:Editor.EverySliderIsMeasured")
set(edit_scans "fran360|${out}/scan_fran360|scan_fran360" "fran_cut|${out}/scan_fran_cut|scan_fran_cut"
               "ict|${out}/scan_ict|scan_ict" "mediapipe|${out}/scan_mediapipe|scan_mediapipe"
               "lee|${out}/demo/scan|capture_demo")
foreach(entry IN LISTS edit_scans)
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 0 name)
  list(GET parts 1 scan)
  list(GET parts 2 fixture)
  add_test(NAME edit_invariants_${name} COMMAND edit_test ${scan} --gtest_filter=${edit_scan_tests})
  set_tests_properties(edit_invariants_${name} PROPERTIES FIXTURES_REQUIRED ${fixture} LABELS "integration;slow"
                       TIMEOUT 900 RESOURCE_LOCK cpu_heavy)
endforeach()

# `facebooth edit` on fran_cut: six controls at once, then the edit list re-applied gives the same mesh.
set(all_controls --set eyes.right=0.3 --set nose_bridge.height=1.2 --set chin.length=1.5 --set apple_cheeks.left=1.2
    --set lower_lip.projection=0.6 --set nose_tip.rotation=-3)
add_test(NAME cli_edit_all_controls
         COMMAND ${CMAKE_COMMAND}
                 "-DCOMMAND=$<TARGET_FILE:facebooth>;-q;edit;${out}/scan_fran_cut;${all_controls};--out;${out}/edit_fran_cut;--force;--json"
                 "-DBOUNDS=max_displacement_mm>1.0;max_displacement_mm<2.5;core_vertices>1000;band_vertices>1000"
                 -P ${PROJECT_SOURCE_DIR}/cmake/CheckJsonBounds.cmake)
set_tests_properties(cli_edit_all_controls PROPERTIES FIXTURES_REQUIRED scan_fran_cut FIXTURES_SETUP edit_fran_cut
                     LABELS "integration;cli")
add_test(NAME cli_edit_reapplies_its_edit_list
         COMMAND ${CMAKE_COMMAND} -DFACEBOOTH=$<TARGET_FILE:facebooth> -DSCAN=${out}/scan_fran_cut
                 -DEDIT=${out}/edit_fran_cut -DOUT=${out}/edit_fran_cut_again
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/CheckEditReapply.cmake)
set_tests_properties(cli_edit_reapplies_its_edit_list PROPERTIES FIXTURES_REQUIRED "scan_fran_cut;edit_fran_cut"
                     LABELS "integration;cli")
# The posed fran_cut (seated 10° chin-down, landmarks.cmake): its right jaw point 3 lies past the cut mesh's edge, which
# made the masseter unavailable until the core grew from either jaw point (regions README, "Seeds"); the right
# slider alone moves the surface by its value.
add_test(NAME cli_edit_masseter_on_the_posed_fran_cut
         COMMAND ${CMAKE_COMMAND}
                 "-DCOMMAND=$<TARGET_FILE:facebooth>;-q;edit;${out}/scan_fran_cut_chin_down;--set;masseter.right=-1.33;--out;${out}/edit_fran_cut_chin_down;--force;--no-pictures;--json"
                 "-DBOUNDS=max_displacement_mm>1.2;max_displacement_mm<1.5;core_vertices>1000"
                 -P ${PROJECT_SOURCE_DIR}/cmake/CheckJsonBounds.cmake)
set_tests_properties(cli_edit_masseter_on_the_posed_fran_cut PROPERTIES FIXTURES_REQUIRED scan_fran_cut_chin_down
                     LABELS "integration;cli")
add_test(NAME cli_controls_json COMMAND facebooth controls --json)
set_tests_properties(cli_controls_json PROPERTIES LABELS "integration;cli"
                     PASS_REGULAR_EXPRESSION "\"name\": \"double_chin\"" FAIL_REGULAR_EXPRESSION "error")

expect_cli_failure(NAME cli_edit_rejects_unknown_control REGEX "unknown control 'nose_job'"
  NOT_WRITTEN ${out}/edit_bad_control ARGS edit ${out}/scan_fran_cut --set nose_job.height=1 --out ${out}/edit_bad_control)
expect_cli_failure(NAME cli_edit_rejects_malformed_setting REGEX "expected CONTROL.SLIDER=VALUE"
  NOT_WRITTEN ${out}/edit_bad_setting ARGS edit ${out}/scan_fran_cut --set chin.projection --out ${out}/edit_bad_setting)
expect_cli_failure(NAME cli_edit_needs_landmarks REGEX "landmarks.json.*missing|missing.*landmarks"
  NOT_WRITTEN ${out}/edit_no_landmarks ARGS edit ${out}/edit_nolm_scan --set chin.projection=1 --out ${out}/edit_no_landmarks)
set_tests_properties(cli_edit_rejects_unknown_control cli_edit_rejects_malformed_setting PROPERTIES
                     FIXTURES_REQUIRED scan_fran_cut)
# A scan folder without landmarks.json: a copy of fran_cut's with the file removed.
add_test(NAME prepare_edit_nolm_copy COMMAND ${CMAKE_COMMAND} -E copy_directory ${out}/scan_fran_cut ${out}/edit_nolm_scan)
add_test(NAME prepare_edit_nolm_remove COMMAND ${CMAKE_COMMAND} -E rm -f ${out}/edit_nolm_scan/landmarks.json)
set_tests_properties(prepare_edit_nolm_copy PROPERTIES FIXTURES_REQUIRED scan_fran_cut FIXTURES_SETUP edit_nolm_copy
                     LABELS integration)
set_tests_properties(prepare_edit_nolm_remove PROPERTIES FIXTURES_REQUIRED edit_nolm_copy FIXTURES_SETUP edit_nolm
                     LABELS integration)
set_tests_properties(cli_edit_needs_landmarks PROPERTIES FIXTURES_REQUIRED edit_nolm)

# fran360 with noise seed 9: its scan has two dangling sliver triangles on its edge inside the double chin's band,
# and the triharmonic band system's diagonal spans 28 .. 4.8e12 there; the plain Cholesky factorization failed
# ("not positive definite") and the control could not be used on that scan. The deformer now retries with a
# relative diagonal shift (appliance/deform README); the edit must succeed and move the core by the slider's 1.5 mm.
add_seed_scan(NAME fran360_seed9 MESH scans/fran/DERIVED_fran_head_360.ply SEED 9)
add_test(NAME cli_edit_double_chin_fran360_seed9
         COMMAND ${CMAKE_COMMAND}
                 "-DCOMMAND=$<TARGET_FILE:facebooth>;-q;edit;${out}/scan_fran360_seed9;--set;double_chin.reduction=1.5;--out;${out}/edit_fran360_seed9;--force;--json"
                 "-DBOUNDS=max_displacement_mm>1.4;max_displacement_mm<1.6;core_vertices>1000;band_vertices>1000"
                 -P ${PROJECT_SOURCE_DIR}/cmake/CheckJsonBounds.cmake)
set_tests_properties(cli_edit_double_chin_fran360_seed9 PROPERTIES FIXTURES_REQUIRED scan_fran360_seed9
                     LABELS "integration;cli")

# Integration tests of the region selection (included by CMakeLists.txt): `facebooth regions` on every shared scan
# (the scan_<name> fixtures of reconstruct.cmake and the demo's Lee scan) selects every part of the paper (no
# "available": false in its JSON) and writes the coloured PLY; bad input is refused with nothing written.
set(regions_scans "fran360|${out}/scan_fran360|scan_fran360" "fran_cut|${out}/scan_fran_cut|scan_fran_cut"
                  "ict|${out}/scan_ict|scan_ict" "mediapipe|${out}/scan_mediapipe|scan_mediapipe"
                  "lee|${out}/demo/scan|capture_demo")
foreach(entry IN LISTS regions_scans)
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 0 name)
  list(GET parts 1 scan)
  list(GET parts 2 fixture)
  add_test(NAME cli_regions_${name}
           COMMAND facebooth -q regions ${scan} --out ${out}/regions_${name}.ply --sheet ${out}/regions_${name}.png
                   --json)
  set_tests_properties(cli_regions_${name} PROPERTIES FIXTURES_REQUIRED ${fixture} FIXTURES_SETUP regions_${name}
                       LABELS integration FAIL_REGULAR_EXPRESSION "\"available\": false")
  add_test(NAME cli_regions_${name}_written COMMAND ${CMAKE_COMMAND} -E cat ${out}/regions_${name}.ply)
  set_tests_properties(cli_regions_${name}_written PROPERTIES FIXTURES_REQUIRED regions_${name} LABELS integration
                       PASS_REGULAR_EXPRESSION "property uchar red")
endforeach()

# Bad input: a scan folder without landmarks.json, an unknown part, a preset with an unknown key.
add_test(NAME prepare_regions_no_landmarks COMMAND ${CMAKE_COMMAND} -E copy_directory ${out}/scan_fran_cut
                                                   ${out}/regions_no_landmarks)
add_test(NAME prepare_regions_no_landmarks_rm COMMAND ${CMAKE_COMMAND} -E rm -f ${out}/regions_no_landmarks/landmarks.json
                                                      ${out}/regions_no_landmarks.ply)
set_tests_properties(prepare_regions_no_landmarks PROPERTIES FIXTURES_REQUIRED scan_fran_cut
                     FIXTURES_SETUP regions_no_lm_copy LABELS integration)
set_tests_properties(prepare_regions_no_landmarks_rm PROPERTIES FIXTURES_REQUIRED regions_no_lm_copy
                     FIXTURES_SETUP regions_no_lm LABELS integration)
expect_cli_failure(NAME cli_regions_needs_landmarks REGEX "landmarks.json: is missing"
  NOT_WRITTEN ${out}/regions_no_landmarks.ply ARGS regions ${out}/regions_no_landmarks --out ${out}/regions_no_landmarks.ply)
set_tests_properties(cli_regions_needs_landmarks PROPERTIES FIXTURES_REQUIRED regions_no_lm)
expect_cli_failure(NAME cli_regions_unknown_part REGEX "--part ears: unknown part"
  NOT_WRITTEN ${out}/regions_bad_part.ply ARGS regions ${out}/scan_fran_cut --part ears --out ${out}/regions_bad_part.ply)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/regions_bad_preset.json "{\"nose_bridge\": {\"banana_mm\": 3}}")
expect_cli_failure(NAME cli_regions_bad_preset REGEX "regions_bad_preset.json: .nose_bridge.banana_mm.: unknown key"
  NOT_WRITTEN ${out}/regions_bad_preset.ply
  ARGS regions ${out}/scan_fran_cut --preset ${CMAKE_CURRENT_BINARY_DIR}/regions_bad_preset.json
       --out ${out}/regions_bad_preset.ply)
set_tests_properties(cli_regions_unknown_part cli_regions_bad_preset PROPERTIES FIXTURES_REQUIRED scan_fran_cut)

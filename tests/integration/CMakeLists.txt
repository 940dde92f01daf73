# Integration tests: the `facebooth` command line on the real shared scans, as a user runs it.
add_executable(capture_check capture_check.cpp)
target_link_libraries(capture_check PRIVATE facebooth::capture facebooth::io GTest::gtest)
facebooth_target_defaults(capture_check)

set(out ${CMAKE_CURRENT_BINARY_DIR}/out)
set(scans
  "fran360|scans/fran/DERIVED_fran_head_360.ply"
  "fran_cut|scans/fran/fran_cut_full.vtk"
  "ict|scans/ict_facekit_neutral/generic_neutral_mesh.obj"
  "mediapipe|scans/mediapipe_canonical/canonical_face_model.obj")
foreach(entry IN LISTS scans)
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 0 name)
  list(GET parts 1 file)
  add_test(NAME simulate_${name}
           COMMAND facebooth -q simulate --mesh ${FACEBOOTH_DATA_DIR}/${file} --scale auto --seed 7
                   --out ${out}/${name} --force --json)
  set_tests_properties(simulate_${name} PROPERTIES FIXTURES_SETUP capture_${name} LABELS "integration;slow"
                       TIMEOUT 600 RESOURCE_LOCK cpu_heavy)
  add_test(NAME capture_check_${name} COMMAND capture_check ${out}/${name})
  set_tests_properties(capture_check_${name} PROPERTIES FIXTURES_REQUIRED capture_${name} LABELS integration)
endforeach()

# The README's main command (its scan is Lee Perry-Smith's head, so that scan is not repeated above).
add_test(NAME demo COMMAND facebooth -q demo --out ${out}/demo --seed 7 --force)
set_tests_properties(demo PROPERTIES FIXTURES_SETUP capture_demo LABELS "integration;slow" TIMEOUT 600
                     RESOURCE_LOCK cpu_heavy)
add_test(NAME capture_check_demo COMMAND capture_check ${out}/demo/capture)
set_tests_properties(capture_check_demo PROPERTIES FIXTURES_REQUIRED capture_demo LABELS integration)

# Bad input: a clear message on stderr, a non-zero exit, and nothing written.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/not_a_mesh.ply "GIF89a an image renamed to .ply, not a mesh")
set(expect ${PROJECT_SOURCE_DIR}/cmake/ExpectFailure.cmake)
add_test(NAME cli_rejects_wrong_magic
         COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:facebooth>;simulate;--mesh;${CMAKE_CURRENT_BINARY_DIR}/not_a_mesh.ply;--out;${out}/bad_magic"
                 "-DEXPECT_REGEX=facebooth simulate: error: .*not_a_mesh.ply" -DOUTPUT_MUST_NOT_EXIST=${out}/bad_magic -P ${expect})
add_test(NAME cli_rejects_bad_scale
         COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:facebooth>;simulate;--mesh;${FACEBOOTH_DATA_DIR}/scans/mediapipe_canonical/canonical_face_model.obj;--scale;banana;--out;${out}/bad_scale"
                 "-DEXPECT_REGEX=--scale must be auto" -DOUTPUT_MUST_NOT_EXIST=${out}/bad_scale -P ${expect})
add_test(NAME cli_rejects_unknown_patterns
         COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:facebooth>;simulate;--mesh;${FACEBOOTH_DATA_DIR}/scans/mediapipe_canonical/canonical_face_model.obj;--patterns;zebra;--out;${out}/bad_patterns"
                 "-DEXPECT_REGEX=unknown pattern set 'zebra'" -DOUTPUT_MUST_NOT_EXIST=${out}/bad_patterns -P ${expect})
add_test(NAME cli_requires_a_mesh
         COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:facebooth>;simulate;--mesh;/nonexistent/face.obj;--out;${out}/missing"
                 "-DEXPECT_REGEX=does not exist|File does not exist" -DOUTPUT_MUST_NOT_EXIST=${out}/missing -P ${expect})
set_tests_properties(cli_rejects_wrong_magic cli_rejects_bad_scale cli_rejects_unknown_patterns cli_requires_a_mesh
                     PROPERTIES LABELS "integration;cli")

# Technician commands: the schedule prints, lights-off on a board whose chip is absent names the chip.
add_test(NAME cli_schedule_json COMMAND facebooth schedule --patterns 26 --json)
set_tests_properties(cli_schedule_json PROPERTIES LABELS "integration;cli"
                     PASS_REGULAR_EXPRESSION "\"frames\"" FAIL_REGULAR_EXPRESSION "error")
file(READ ${PROJECT_SOURCE_DIR}/firmware/board/boards/rpi5.json rpi5_board)
string(REPLACE "pinctrl-rp1" "facebooth-absent-chip" absent_board "${rpi5_board}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/absent_chip_board.json "${absent_board}")
add_test(NAME cli_lights_off_names_a_missing_chip
         COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:facebooth>;lights-off;--board;${CMAKE_CURRENT_BINARY_DIR}/absent_chip_board.json"
                 "-DEXPECT_REGEX=GPIO chip 'facebooth-absent-chip' not found" -P ${expect})
set_tests_properties(cli_lights_off_names_a_missing_chip PROPERTIES LABELS "integration;cli")

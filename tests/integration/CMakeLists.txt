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
# The rest of the main job: the edit, its measurements and the report.
add_test(NAME demo_writes_every_step COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_demo.sh ${out}/demo)
set_tests_properties(demo_writes_every_step PROPERTIES FIXTURES_REQUIRED capture_demo LABELS integration)

# Bad input: a clear message on stderr, a non-zero exit, and nothing written.
# expect_cli_failure(NAME <test> REGEX <stderr regex> [NOT_WRITTEN <path>] ARGS <facebooth arguments...>)
function(expect_cli_failure)
  cmake_parse_arguments(ARG "" "NAME;REGEX;NOT_WRITTEN" "ARGS" ${ARGN})
  add_test(NAME ${ARG_NAME}
           COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:facebooth>;${ARG_ARGS}" "-DEXPECT_REGEX=${ARG_REGEX}"
                   "-DOUTPUT_MUST_NOT_EXIST=${ARG_NOT_WRITTEN}" -P ${PROJECT_SOURCE_DIR}/cmake/ExpectFailure.cmake)
  set_tests_properties(${ARG_NAME} PROPERTIES LABELS "integration;cli")
endfunction()

# A shared scan captured with another noise seed and reconstructed (repeatability and seed-specific cases):
# fixtures capture_<NAME> and scan_<NAME>, folders out/<NAME> and out/scan_<NAME>.
# add_seed_scan(NAME <name> MESH <path under FACEBOOTH_DATA_DIR> SEED <n> [POSE <simulate options: --yaw 20 ...>])
function(add_seed_scan)
  cmake_parse_arguments(ARG "" "NAME;MESH;SEED" "POSE" ${ARGN})
  add_test(NAME simulate_${ARG_NAME}
           COMMAND facebooth -q simulate --mesh ${FACEBOOTH_DATA_DIR}/${ARG_MESH} --scale auto --seed ${ARG_SEED}
                   ${ARG_POSE} --out ${out}/${ARG_NAME} --force --json)
  set_tests_properties(simulate_${ARG_NAME} PROPERTIES FIXTURES_SETUP capture_${ARG_NAME}
                       LABELS "integration;slow" TIMEOUT 600 RESOURCE_LOCK cpu_heavy)
  add_test(NAME reconstruct_${ARG_NAME}
           COMMAND facebooth -q reconstruct ${out}/${ARG_NAME} --out ${out}/scan_${ARG_NAME} --force --json)
  set_tests_properties(reconstruct_${ARG_NAME} PROPERTIES FIXTURES_REQUIRED capture_${ARG_NAME}
                       FIXTURES_SETUP scan_${ARG_NAME} LABELS "integration;slow" TIMEOUT 600
                       RESOURCE_LOCK cpu_heavy PASS_REGULAR_EXPRESSION "\"format\": \"facebooth-scan-report\"")
endfunction()

set(face ${FACEBOOTH_DATA_DIR}/scans/mediapipe_canonical/canonical_face_model.obj)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/not_a_mesh.ply "GIF89a an image renamed to .ply, not a mesh")
expect_cli_failure(NAME cli_rejects_wrong_magic REGEX "facebooth simulate: error: .*not_a_mesh.ply"
  NOT_WRITTEN ${out}/bad_magic ARGS simulate --mesh ${CMAKE_CURRENT_BINARY_DIR}/not_a_mesh.ply --out ${out}/bad_magic)
expect_cli_failure(NAME cli_rejects_bad_scale REGEX "--scale must be auto"
  NOT_WRITTEN ${out}/bad_scale ARGS simulate --mesh ${face} --scale banana --out ${out}/bad_scale)
expect_cli_failure(NAME cli_rejects_unknown_patterns REGEX "unknown pattern set 'zebra'"
  NOT_WRITTEN ${out}/bad_patterns ARGS simulate --mesh ${face} --patterns zebra --out ${out}/bad_patterns)
expect_cli_failure(NAME cli_rejects_a_seat_out_of_view
  REGEX "--offset 200,0 mm at --seat 500 mm puts the nose tip at pixel \\(1641, 546\\) of the centre camera's"
  NOT_WRITTEN ${out}/off_view ARGS simulate --mesh ${face} --offset=200,0 --out ${out}/off_view)
expect_cli_failure(NAME cli_rejects_a_one_number_offset REGEX "--offset: At least 2 required"
  NOT_WRITTEN ${out}/one_offset ARGS simulate --mesh ${face} --offset 30 --out ${out}/one_offset)
expect_cli_failure(NAME cli_rejects_a_front_along_the_up_axis
  REGEX "the face cannot look along the scan's up axis \\(--front -y with --up \\+y\\)"
  NOT_WRITTEN ${out}/front_up ARGS simulate --mesh ${face} --up +y --front -y --out ${out}/front_up)
expect_cli_failure(NAME cli_rejects_an_unknown_up_axis REGEX "up axis 'top': expected auto, \\+y"
  NOT_WRITTEN ${out}/up_top ARGS simulate --mesh ${face} --up top --out ${out}/up_top)
expect_cli_failure(NAME cli_requires_a_mesh REGEX "does not exist|File does not exist"
  NOT_WRITTEN ${out}/missing ARGS simulate --mesh /nonexistent/face.obj --out ${out}/missing)

# Technician commands: the schedule prints, lights-off on a board whose chip is absent names the chip.
add_test(NAME cli_schedule_json COMMAND facebooth schedule --patterns 26 --json)
set_tests_properties(cli_schedule_json PROPERTIES LABELS "integration;cli"
                     PASS_REGULAR_EXPRESSION "\"frames\"" FAIL_REGULAR_EXPRESSION "error")
file(READ ${PROJECT_SOURCE_DIR}/firmware/board/boards/rpi5.json rpi5_board)
string(REPLACE "pinctrl-rp1" "facebooth-absent-chip" absent_board "${rpi5_board}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/absent_chip_board.json "${absent_board}")
expect_cli_failure(NAME cli_lights_off_names_a_missing_chip REGEX "GPIO chip 'facebooth-absent-chip' not found"
  ARGS lights-off --board ${CMAKE_CURRENT_BINARY_DIR}/absent_chip_board.json)

# The commands of the reconstruction issue, one file each.
include(${CMAKE_CURRENT_SOURCE_DIR}/calibrate.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/reconstruct.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/compare.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/landmarks.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/edit.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/measure.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/regions.cmake)

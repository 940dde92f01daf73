# Integration tests of `facebooth reconstruct` (included by CMakeLists.txt): every shared scan's simulated capture
# (the simulate_<name> fixtures above, default realistic noise) -> SCAN_DIR -> `facebooth compare` against the
# simulator's truth, with the accuracy asserted at loose bounds (the exact figures are the benchmark's and the
# closing note's: face RMS ≤ 0.10 mm, p95 ≤ 0.3 mm, completeness ≥ 98 % is the target).
# (The demo reconstructs its own capture into ${out}/demo/scan: its accuracy is checked below the loop.)
set(recon_scans fran360 fran_cut ict mediapipe)
foreach(name IN LISTS recon_scans)
  set(capture ${out}/${name})
  add_test(NAME reconstruct_${name}
           COMMAND facebooth -q reconstruct ${capture} --out ${out}/scan_${name} --force --json)
  set_tests_properties(reconstruct_${name} PROPERTIES FIXTURES_REQUIRED capture_${name}
                       FIXTURES_SETUP scan_${name} LABELS "integration;slow" TIMEOUT 600 RESOURCE_LOCK cpu_heavy
                       PASS_REGULAR_EXPRESSION "\"format\": \"facebooth-scan-report\"")
  # Every scan reaches >= 98.99 % (fran360, the darkest skin: 85.7 % before the decoder's phase-precision test,
  # 94.4 % with it, 99.0 % since the patterns are exposed for the dark skin and the clipped steps of the brightest
  # are read from the rest; see the structured_light README).
  set(min_completeness 0.97)
  add_test(NAME reconstruct_accuracy_${name}
           COMMAND ${CMAKE_COMMAND}
                   "-DCOMMAND=$<TARGET_FILE:facebooth>;compare;--reference;${capture}/truth/mesh.ply;--scan;${out}/scan_${name}/mesh.ply;--json"
                   "-DBOUNDS=rms_mm<0.2;p95_mm<0.5;completeness>${min_completeness}"
                   -P ${PROJECT_SOURCE_DIR}/cmake/CheckJsonBounds.cmake)
  set_tests_properties(reconstruct_accuracy_${name} PROPERTIES FIXTURES_REQUIRED scan_${name} LABELS integration)
endforeach()

add_test(NAME reconstruct_accuracy_demo
         COMMAND ${CMAKE_COMMAND}
                 "-DCOMMAND=$<TARGET_FILE:facebooth>;compare;--reference;${out}/demo/capture/truth/mesh.ply;--scan;${out}/demo/scan/mesh.ply;--json"
                 "-DBOUNDS=rms_mm<0.2;p95_mm<0.5;completeness>0.95" -P ${PROJECT_SOURCE_DIR}/cmake/CheckJsonBounds.cmake)
set_tests_properties(reconstruct_accuracy_demo PROPERTIES FIXTURES_REQUIRED capture_demo LABELS integration)

# Bad input: nothing written, a message that names the problem.
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/not_a_capture)
expect_cli_failure(NAME cli_reconstruct_needs_a_capture REGEX "manifest.json.*capture folder"
  NOT_WRITTEN ${out}/scan_bad ARGS reconstruct ${CMAKE_CURRENT_BINARY_DIR}/not_a_capture --out ${out}/scan_bad)
expect_cli_failure(NAME cli_reconstruct_refuses_to_overwrite REGEX "exists and is not empty"
  ARGS reconstruct ${CMAKE_CURRENT_BINARY_DIR}/not_a_capture --out ${CMAKE_CURRENT_SOURCE_DIR})

# A capture with one frame file gone (a copy of the mediapipe capture): the error names the file.
add_test(NAME prepare_capture_missing_frame
         COMMAND ${CMAKE_COMMAND} -E rm -f ${out}/missing_frame/cameras/right/20_col_phase_02.png)
add_test(NAME prepare_capture_copy COMMAND ${CMAKE_COMMAND} -E copy_directory ${out}/mediapipe ${out}/missing_frame)
set_tests_properties(prepare_capture_copy PROPERTIES FIXTURES_REQUIRED capture_mediapipe
                     FIXTURES_SETUP capture_copy LABELS integration)
set_tests_properties(prepare_capture_missing_frame PROPERTIES FIXTURES_REQUIRED capture_copy
                     FIXTURES_SETUP capture_missing_frame LABELS integration)
expect_cli_failure(NAME cli_reconstruct_names_a_missing_frame REGEX "20_col_phase_02.png"
  NOT_WRITTEN ${out}/scan_missing_frame ARGS reconstruct ${out}/missing_frame --out ${out}/scan_missing_frame)
set_tests_properties(cli_reconstruct_names_a_missing_frame PROPERTIES FIXTURES_REQUIRED capture_missing_frame)
# The calibration of another booth (the capture's rig with its cameras at half resolution) does not fit.
file(READ ${PROJECT_SOURCE_DIR}/appliance/simulator/config/default_rig.json default_rig)
string(REPLACE "\"width\": 1456" "\"width\": 728" other_rig "${default_rig}")
string(REPLACE "\"height\": 1088" "\"height\": 544" other_rig "${other_rig}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/other_booth_rig.json "${other_rig}")
expect_cli_failure(NAME cli_reconstruct_rejects_a_rig_that_does_not_fit REGEX "does not fit"
  NOT_WRITTEN ${out}/scan_other_rig
  ARGS reconstruct ${out}/mediapipe --rig ${CMAKE_CURRENT_BINARY_DIR}/other_booth_rig.json --out ${out}/scan_other_rig)
set_tests_properties(cli_reconstruct_rejects_a_rig_that_does_not_fit PROPERTIES FIXTURES_REQUIRED capture_mediapipe)

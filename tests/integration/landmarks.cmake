# Integration tests of the landmarks (included by CMakeLists.txt): `facebooth reconstruct` writes landmarks.json for
# every shared scan (the scan_<name> fixtures of reconstruct.cmake and the demo); landmark_eval measures them against
# the simulator's truth (the exact figures are in appliance/landmarks/README.md and the issue note). The issue's
# target, a lifting error of mean ≤ 0.5 mm, is asserted on Fran and Lee (fran360, fran_cut, the demo's Lee: inner
# points 17-67; the jaw contour 0-16 is a silhouette whose scan edge differs from the truth's: fran360 1.5 mm over all
# 68); ICT's truth has open eye sockets and mouth, so its bounds hold what it reaches, so that a regression still
# fails. `facebooth landmarks` recomputes, keeps manual corrections, draws
# the picture and refuses bad input.
set(ict_indices ${FACEBOOTH_DATA_DIR}/scans/ict_facekit_neutral/landmark_vertex_indices.txt)
set(lm_bounds_fran_cut "captures.0.lifting_error_inner_17_67.mean_mm<0.5;captures.0.lifting_error.mean_mm<1.0")
set(lm_bounds_fran360 "captures.0.lifting_error_inner_17_67.mean_mm<0.5;captures.0.lifting_error.mean_mm<2.0")
set(lm_bounds_ict "captures.0.lifting_error_inner_17_67.mean_mm<2.5;captures.0.ict_error_inner_17_67.mean_mm<6.5")
foreach(name IN ITEMS fran360 fran_cut ict)
  set(extra "")
  set(bounds "${lm_bounds_${name}};captures.0.lifting_error.points>60")
  if(name STREQUAL "ict")
    set(extra "--ict-indices;${ict_indices}")
  endif()
  add_test(NAME landmarks_accuracy_${name}
           COMMAND ${CMAKE_COMMAND}
                   "-DCOMMAND=$<TARGET_FILE:landmark_eval>;${out}/${name};--scans;${out}/scan_${name};${extra};--json"
                   "-DBOUNDS=${bounds}" -P ${PROJECT_SOURCE_DIR}/cmake/CheckJsonBounds.cmake)
  set_tests_properties(landmarks_accuracy_${name} PROPERTIES FIXTURES_REQUIRED "scan_${name};capture_${name}"
                       LABELS integration)
endforeach()
add_test(NAME landmarks_accuracy_demo
         COMMAND ${CMAKE_COMMAND}
                 "-DCOMMAND=$<TARGET_FILE:landmark_eval>;${out}/demo/capture;--scans;${out}/demo/scan;--json"
                 "-DBOUNDS=captures.0.lifting_error_inner_17_67.mean_mm<0.5;captures.0.lifting_error.mean_mm<1.0;captures.0.lifting_error.points>60"
                 -P ${PROJECT_SOURCE_DIR}/cmake/CheckJsonBounds.cmake)
set_tests_properties(landmarks_accuracy_demo PROPERTIES FIXTURES_REQUIRED capture_demo LABELS integration)

# A posed face (fran_cut seated 10° chin-down): point 4's ray passes 40 mm beyond the scan's edge, where neither a
# contour point nor a hole fit reaches; it was missing, and the masseter with it. It now goes on its ray at its jaw
# neighbours' depth (flag jaw-interpolated, confidence 0.2: 2.6 mm from the truth's), so all 68 points are there.
add_seed_scan(NAME fran_cut_chin_down MESH scans/fran/DERIVED_fran_cut_full.obj SEED 7 POSE --pitch -10)
add_test(NAME landmarks_posed_fran_cut_chin_down
         COMMAND ${CMAKE_COMMAND}
                 "-DCOMMAND=$<TARGET_FILE:landmark_eval>;${out}/fran_cut_chin_down;--scans;${out}/scan_fran_cut_chin_down;--json"
                 "-DBOUNDS=captures.0.lifting_error.points>67;captures.0.points.4.confidence>0.1;captures.0.points.4.confidence<0.3;captures.0.lifting_error_inner_17_67.mean_mm<1.0;captures.0.lifting_error.mean_mm<1.5"
                 -P ${PROJECT_SOURCE_DIR}/cmake/CheckJsonBounds.cmake)
set_tests_properties(landmarks_posed_fran_cut_chin_down PROPERTIES
                     FIXTURES_REQUIRED "scan_fran_cut_chin_down;capture_fran_cut_chin_down" LABELS integration)

# A manual correction, then a recompute that keeps it, then the picture from the saved landmarks (on a copy of the
# fran_cut scan, so the accuracy test above reads the scan as reconstructed).
add_test(NAME prepare_landmarks_copy COMMAND ${CMAKE_COMMAND} -E copy_directory ${out}/scan_fran_cut ${out}/lm_fran_cut)
set_tests_properties(prepare_landmarks_copy PROPERTIES FIXTURES_REQUIRED scan_fran_cut FIXTURES_SETUP lm_copy
                     LABELS integration)
set(manual_regex "\"name\": \"submental\",[^}]*\"source\": \"manual\"")
add_test(NAME cli_landmarks_manual_set
         COMMAND facebooth -q landmarks ${out}/lm_fran_cut --set submental=1.5,60,470 --json)
set_tests_properties(cli_landmarks_manual_set PROPERTIES FIXTURES_REQUIRED lm_copy FIXTURES_SETUP lm_manual
                     LABELS integration PASS_REGULAR_EXPRESSION "${manual_regex}")
add_test(NAME cli_landmarks_recompute_keeps_manual COMMAND facebooth -q landmarks ${out}/lm_fran_cut --json)
set_tests_properties(cli_landmarks_recompute_keeps_manual PROPERTIES FIXTURES_REQUIRED lm_manual
                     FIXTURES_SETUP lm_recomputed LABELS integration PASS_REGULAR_EXPRESSION "${manual_regex}")
add_test(NAME cli_landmarks_picture
         COMMAND facebooth -q landmarks ${out}/lm_fran_cut --no-detect --picture ${out}/lm_fran_cut_picture.png)
set_tests_properties(cli_landmarks_picture PROPERTIES FIXTURES_REQUIRED lm_recomputed FIXTURES_SETUP lm_picture
                     LABELS integration)
add_test(NAME cli_landmarks_picture_written COMMAND ${CMAKE_COMMAND} -E cat ${out}/lm_fran_cut_picture.png)
set_tests_properties(cli_landmarks_picture_written PROPERTIES FIXTURES_REQUIRED lm_picture LABELS integration
                     PASS_REGULAR_EXPRESSION "PNG")

# Bad input: a clear message; landmarks.json untouched.
expect_cli_failure(NAME cli_landmarks_unknown_name REGEX "unknown landmark name 'banana'"
  ARGS landmarks ${out}/lm_fran_cut --set banana=1,2,3)
expect_cli_failure(NAME cli_landmarks_bad_position REGEX "three numbers X,Y,Z"
  ARGS landmarks ${out}/lm_fran_cut --set pronasale=1,2)
set_tests_properties(cli_landmarks_unknown_name cli_landmarks_bad_position PROPERTIES FIXTURES_REQUIRED lm_picture)
expect_cli_failure(NAME cli_landmarks_needs_a_scan REGEX "mesh.ply is missing"
  ARGS landmarks ${CMAKE_CURRENT_BINARY_DIR}/not_a_capture)

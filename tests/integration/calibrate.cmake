# Integration tests of `facebooth calibrate` and `facebooth simulate-calibration` (included by CMakeLists.txt).
set(procam ${FACEBOOTH_DATA_DIR}/structured_light/procam_calibration_chessboard)
set(procam_dirs ${procam}/capture_0 ${procam}/capture_1 ${procam}/capture_2 ${procam}/capture_3 ${procam}/capture_4)

# The real captures (one camera, OpenCV Gray code): the rig and the issue's RMS target (stereo ≤ 0.6 px).
add_test(NAME calibrate_real_captures
         COMMAND facebooth -q calibrate ${procam_dirs} --board 7x9 --square 75 --out ${out}/calibrate_real/rig.json
                 --force --json)
set_tests_properties(calibrate_real_captures PROPERTIES LABELS "integration;cli"
  PASS_REGULAR_EXPRESSION "\"stereo_rms_px\": 0\\.[0-5][0-9]*"
  FAIL_REGULAR_EXPRESSION "error")
# The parent folder stands for its capture folders (graycode_pattern/ is not one).
add_test(NAME calibrate_real_captures_parent
         COMMAND facebooth -q calibrate ${procam} --board 7x9 --square 75 --out ${out}/calibrate_real/rig_parent.json
                 --force)
set_tests_properties(calibrate_real_captures_parent PROPERTIES LABELS "integration;cli"
  PASS_REGULAR_EXPRESSION "camera +RMS camera 0\\.[0-9]+ px, projector 0\\.[0-9]+ px, stereo 0\\.[0-5][0-9]* px; 5 of 5")

# The simulated booth: 8 board poses through the default rig, rendered once (the fixture calibration_sim), then
# calibrated against the rig that rendered them (the CLI compares with true_rig.json beside the poses). Asserted on
# the joint refinement (the default): the issue's tolerances, intrinsics within 0.1 %, rotations within 0.05° and
# every |Δt| below 0.1 mm ("truth"). The 8 poses are 4 that every camera sees whole and 2 toward opposite corners of
# each side camera's image; the former 7 poses, all seen by every camera, left the right camera at 0.14 mm
# (appliance/calibration/README.md, "What limits the extrinsics"). The suite's longest test.
add_test(NAME simulate_calibration
         COMMAND facebooth -q simulate-calibration --out ${out}/calibration_sim --poses 8 --seed 7 --force)
set_tests_properties(simulate_calibration PROPERTIES FIXTURES_SETUP calibration_sim LABELS "integration;slow"
                     TIMEOUT 900 RESOURCE_LOCK cpu_heavy)
add_test(NAME calibrate_simulated
         COMMAND facebooth -q calibrate ${out}/calibration_sim --out ${out}/calibration_sim_rig.json --force --json)
# "truth" comes after "pairwise_truth" (printed with the joint refinement) in the JSON: its verdicts follow
# "truth": { (keys in alphabetical order).
set_tests_properties(calibrate_simulated PROPERTIES FIXTURES_REQUIRED calibration_sim LABELS "integration;slow"
  TIMEOUT 600 PASS_REGULAR_EXPRESSION
  "\"truth\": {.*\"intrinsics_within_tolerance\": true[^}]*\"max_t_mm\": 0\\.0[0-9]*[^}]*\"rotations_within_tolerance\": true[^}]*\"translations_within_tolerance\": true")

# Bad input: a clear message, a non-zero exit, no rig.json.
expect_cli_failure(NAME calibrate_requires_folders REGEX "CAPTURE_DIRS is required"
  NOT_WRITTEN ${out}/calibrate_bad/none.json ARGS calibrate --out ${out}/calibrate_bad/none.json)
expect_cli_failure(NAME calibrate_needs_a_board_spec REGEX "capture_0: the capture does not name its chessboard"
  NOT_WRITTEN ${out}/calibrate_bad/noboard.json ARGS calibrate ${procam_dirs} --out ${out}/calibrate_bad/noboard.json)
expect_cli_failure(NAME calibrate_rejects_a_folder_without_the_board
  REGEX "capture_0: no camera finds the whole 11×12 chessboard"
  NOT_WRITTEN ${out}/calibrate_bad/wrongboard.json
  ARGS calibrate ${procam_dirs} --board 11x12 --square 30 --out ${out}/calibrate_bad/wrongboard.json)
expect_cli_failure(NAME calibrate_rejects_a_face_capture REGEX "no camera finds the whole 9×6 chessboard"
  NOT_WRITTEN ${out}/calibrate_bad/face.json
  ARGS calibrate ${out}/mediapipe --board 9x6 --square 16 --out ${out}/calibrate_bad/face.json)
set_tests_properties(calibrate_rejects_a_face_capture PROPERTIES FIXTURES_REQUIRED capture_mediapipe)
expect_cli_failure(NAME calibrate_rejects_a_bad_board_option REGEX "--board must be COLSxROWS"
  ARGS calibrate ${procam_dirs} --board seven --square 75 --out ${out}/calibrate_bad/badopt.json)
expect_cli_failure(NAME calibrate_rejects_an_unknown_folder REGEX "not a capture folder"
  ARGS calibrate ${procam}/graycode_pattern --board 7x9 --square 75 --out ${out}/calibrate_bad/unknown.json)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/existing_rig.json "{}")
expect_cli_failure(NAME calibrate_refuses_to_overwrite REGEX "existing_rig.json: exists \\(pass --force"
  ARGS calibrate ${procam_dirs} --board 7x9 --square 75 --out ${CMAKE_CURRENT_BINARY_DIR}/existing_rig.json)
# Mismatched camera sizes: poses of the default booth mixed with poses rendered at half its camera resolution.
file(READ ${PROJECT_SOURCE_DIR}/appliance/simulator/config/default_rig.json default_rig)
string(REPLACE "\"width\": 1456" "\"width\": 728" half_rig "${default_rig}")
string(REPLACE "\"height\": 1088" "\"height\": 544" half_rig "${half_rig}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/half_camera_rig.json "${half_rig}")
add_test(NAME simulate_calibration_half
         COMMAND facebooth -q simulate-calibration --out ${out}/calibration_half --poses 3 --seed 3 --force
                 --rig ${CMAKE_CURRENT_BINARY_DIR}/half_camera_rig.json)
set_tests_properties(simulate_calibration_half PROPERTIES FIXTURES_SETUP calibration_half LABELS "integration;slow"
                     TIMEOUT 600 RESOURCE_LOCK cpu_heavy)
expect_cli_failure(NAME calibrate_rejects_mismatched_camera_sizes REGEX "camera 'left' frames are 728×544, not 1456×1088"
  NOT_WRITTEN ${out}/calibrate_bad/mixed.json
  ARGS calibrate ${out}/calibration_sim/pose_00 ${out}/calibration_sim/pose_01 ${out}/calibration_half/pose_00
       --out ${out}/calibrate_bad/mixed.json)
set_tests_properties(calibrate_rejects_mismatched_camera_sizes PROPERTIES
                     FIXTURES_REQUIRED "calibration_sim;calibration_half")
expect_cli_failure(NAME simulate_calibration_rejects_pose_count REGEX "calibration poses: need 3..20, got 2"
  NOT_WRITTEN ${out}/calibration_bad ARGS simulate-calibration --out ${out}/calibration_bad --poses 2)

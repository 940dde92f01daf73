# Integration tests of `facebooth measure` and `facebooth report` (issue 6; included by CMakeLists.txt) on the
# fran_cut reconstruction (the scan_fran_cut fixture of reconstruct.cmake): the identity gives every delta exactly 0
# (the scan as its own --edited, and an edit with every slider at 0), a chin projection edit moves chin_projection
# forward and adds volume, bad input fails with a clear message and writes nothing.
set(measure_scan ${out}/scan_fran_cut)
add_test(NAME cli_measure_identity_scan_itself
         COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:facebooth>;-q;measure;${measure_scan};--edited;${measure_scan};--json"
                 -DZERO_DELTAS=1 -DNO_UNCERTAINTY=1 -P ${CMAKE_CURRENT_SOURCE_DIR}/CheckMeasure.cmake)
set_tests_properties(cli_measure_identity_scan_itself PROPERTIES FIXTURES_REQUIRED scan_fran_cut
                     LABELS "integration;cli")

add_test(NAME prepare_measure_zero_edit
         COMMAND facebooth -q edit ${measure_scan} --set chin.projection=0 --set nose_bridge.height=0
                 --out ${out}/measure_zero_edit --force --no-pictures)
set_tests_properties(prepare_measure_zero_edit PROPERTIES FIXTURES_REQUIRED scan_fran_cut
                     FIXTURES_SETUP measure_zero_edit LABELS "integration;cli")
add_test(NAME cli_measure_identity_zero_sliders
         COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:facebooth>;-q;measure;${measure_scan};--edited;${out}/measure_zero_edit;--json"
                 -DZERO_DELTAS=1 -P ${CMAKE_CURRENT_SOURCE_DIR}/CheckMeasure.cmake)
set_tests_properties(cli_measure_identity_zero_sliders PROPERTIES FIXTURES_REQUIRED "scan_fran_cut;measure_zero_edit"
                     LABELS "integration;cli")

# chin.projection = +0.5 mm pushes the chin along its normals: the pogonion comes forward by most of it (0.35 mm
# measured; the normals at the pogonion lean from the face frame's z) and the edit adds volume (+0.42 ml). At +1 mm
# and more the row jumps instead (+13.6 mm at 1 mm, +14.2 mm at 2 mm, max vertex displacement 1 / 2 mm): measureFace's
# pogonion search changes its range (appliance/measure/README.md, "The commands": open), so the test stays below it.
add_test(NAME prepare_measure_chin_edit
         COMMAND facebooth -q edit ${measure_scan} --set chin.projection=0.5 --out ${out}/measure_chin_edit --force
                 --no-pictures)
set_tests_properties(prepare_measure_chin_edit PROPERTIES FIXTURES_REQUIRED scan_fran_cut
                     FIXTURES_SETUP measure_chin_edit LABELS "integration;cli")
add_test(NAME cli_measure_chin_projection_edit
         COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:facebooth>;-q;measure;${measure_scan};--edited;${out}/measure_chin_edit;--json"
                 -DROW=chin_projection -DMIN_DELTA=0.2 -DMAX_DELTA=0.5 -DVOLUME_SIGN=+
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/CheckMeasure.cmake)
set_tests_properties(cli_measure_chin_projection_edit PROPERTIES FIXTURES_REQUIRED "scan_fran_cut;measure_chin_edit"
                     LABELS "integration;cli")

# --spread: the uncertainty column comes from the file, null for the rows it does not name; a malformed one fails.
file(WRITE ${out}/measure_spread.json
     "{\"measurements\": [{\"name\": \"chin_projection\", \"uncertainty\": 0.125}, {\"name\": \"nasal_length\", \"uncertainty\": null}]}\n")
file(WRITE ${out}/measure_spread_bad.json "{\"rows\": []}\n")
add_test(NAME cli_measure_spread_file
         COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:facebooth>;-q;measure;${measure_scan};--edited;${measure_scan};--spread;${out}/measure_spread.json;--json"
                 -DUNCERTAINTY_ROW=chin_projection -DUNCERTAINTY=0.125 -P ${CMAKE_CURRENT_SOURCE_DIR}/CheckMeasure.cmake)
set_tests_properties(cli_measure_spread_file PROPERTIES FIXTURES_REQUIRED scan_fran_cut LABELS "integration;cli")
expect_cli_failure(NAME cli_measure_rejects_bad_spread REGEX "measure_spread_bad.json.*no \"measurements\" list"
  ARGS measure ${measure_scan} --spread ${out}/measure_spread_bad.json)
set_tests_properties(cli_measure_rejects_bad_spread PROPERTIES FIXTURES_REQUIRED scan_fran_cut)

# Bad input: a missing scan folder, a missing --edited folder, an --edited mesh of another topology (the fran 360
# head copied into a folder as mesh.ply).
expect_cli_failure(NAME cli_measure_rejects_missing_scan REGEX "measure_no_such_scan"
  ARGS measure ${out}/measure_no_such_scan --json)
expect_cli_failure(NAME cli_measure_rejects_missing_edited REGEX "measure_no_such_edit.*not a folder"
  ARGS measure ${measure_scan} --edited ${out}/measure_no_such_edit)
file(MAKE_DIRECTORY ${out}/measure_other_topology)
add_test(NAME prepare_measure_other_topology
         COMMAND ${CMAKE_COMMAND} -E copy ${FACEBOOTH_DATA_DIR}/scans/fran/DERIVED_fran_head_360.ply
                 ${FACEBOOTH_DATA_DIR}/scans/fran/fran_texture_512.png ${out}/measure_other_topology/)
add_test(NAME prepare_measure_other_topology_name
         COMMAND ${CMAKE_COMMAND} -E rename ${out}/measure_other_topology/DERIVED_fran_head_360.ply
                 ${out}/measure_other_topology/mesh.ply)
set_tests_properties(prepare_measure_other_topology PROPERTIES FIXTURES_SETUP measure_other_topology_copy
                     LABELS integration)
set_tests_properties(prepare_measure_other_topology_name PROPERTIES FIXTURES_REQUIRED measure_other_topology_copy
                     FIXTURES_SETUP measure_other_topology LABELS integration)
expect_cli_failure(NAME cli_measure_rejects_other_topology REGEX "has not the scan's topology"
  ARGS measure ${measure_scan} --edited ${out}/measure_other_topology)
set_tests_properties(cli_measure_rejects_missing_edited PROPERTIES FIXTURES_REQUIRED scan_fran_cut)
set_tests_properties(cli_measure_rejects_other_topology PROPERTIES
                     FIXTURES_REQUIRED "scan_fran_cut;measure_other_topology")

# `facebooth report` on the chin edit: a 1-2 page A4 PDF poppler renders, PNG pages, the disclaimer and the table in
# the PDF's text (skipped, exit 77, without poppler-utils).
add_test(NAME cli_report_pdf
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_report.sh $<TARGET_FILE:facebooth> ${measure_scan}
                 ${out}/measure_chin_edit ${out}/report_chin)
set_tests_properties(cli_report_pdf PROPERTIES FIXTURES_REQUIRED "scan_fran_cut;measure_chin_edit"
                     LABELS "integration;cli" SKIP_RETURN_CODE 77)
file(MAKE_DIRECTORY ${out}/report_bad)
expect_cli_failure(NAME cli_report_rejects_missing_edited REGEX "report_no_such_edit.*not a folder"
  NOT_WRITTEN ${out}/report_bad/missing_edit.pdf
  ARGS report ${measure_scan} --edited ${out}/report_no_such_edit --out ${out}/report_bad/missing_edit.pdf)
expect_cli_failure(NAME cli_report_rejects_other_topology REGEX "has not the scan's topology"
  NOT_WRITTEN ${out}/report_bad/other_topology.pdf
  ARGS report ${measure_scan} --edited ${out}/measure_other_topology --out ${out}/report_bad/other_topology.pdf)
expect_cli_failure(NAME cli_report_rejects_missing_out_folder REGEX "report_no_such_folder.*does not exist"
  ARGS report ${measure_scan} --edited ${out}/measure_chin_edit --out ${out}/report_no_such_folder/report.pdf)
expect_cli_failure(NAME cli_report_rejects_non_pdf REGEX "--out must name a .pdf file"
  NOT_WRITTEN ${out}/report_bad/report.png
  ARGS report ${measure_scan} --edited ${out}/measure_chin_edit --out ${out}/report_bad/report.png)
set_tests_properties(cli_report_rejects_missing_edited PROPERTIES FIXTURES_REQUIRED scan_fran_cut)
set_tests_properties(cli_report_rejects_other_topology PROPERTIES
                     FIXTURES_REQUIRED "scan_fran_cut;measure_other_topology")
set_tests_properties(cli_report_rejects_missing_out_folder cli_report_rejects_non_pdf PROPERTIES
                     FIXTURES_REQUIRED "scan_fran_cut;measure_chin_edit")

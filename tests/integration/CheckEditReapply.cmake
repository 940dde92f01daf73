# Runs `facebooth edit SCAN --edits EDIT/edits.json --out OUT` and checks that the mesh it writes is byte for byte
# the mesh of EDIT (the edited mesh is a pure function of the scan and the edit list).
execute_process(COMMAND ${FACEBOOTH} -q edit ${SCAN} --edits ${EDIT}/edits.json --out ${OUT} --force --no-pictures
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "facebooth edit --edits failed (${rc}): ${err}")
endif()
file(SHA256 ${EDIT}/mesh.ply first)
file(SHA256 ${OUT}/mesh.ply second)
if(NOT first STREQUAL second)
  message(FATAL_ERROR "re-applying ${EDIT}/edits.json gave a different mesh (${first} vs ${second})")
endif()
message(STATUS "the edit list re-applies to the same mesh (${first})")

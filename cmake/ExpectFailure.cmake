# cmake -DCOMMAND="a;b;c" -DEXPECT_REGEX=... -P ExpectFailure.cmake
# Passes when COMMAND exits non-zero AND its stderr matches EXPECT_REGEX (a clear error message), and when
# OUTPUT_MUST_NOT_EXIST (optional) was not created (nothing half-written).
execute_process(COMMAND ${COMMAND} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0)
  message(FATAL_ERROR "expected a failure, got exit 0\nstdout: ${out}\nstderr: ${err}")
endif()
if(NOT err MATCHES "${EXPECT_REGEX}")
  message(FATAL_ERROR "exit ${rc}, but stderr does not match '${EXPECT_REGEX}':\n${err}")
endif()
if(OUTPUT_MUST_NOT_EXIST AND EXISTS "${OUTPUT_MUST_NOT_EXIST}")
  message(FATAL_ERROR "a failed run left ${OUTPUT_MUST_NOT_EXIST} behind")
endif()
message(STATUS "failed as expected (exit ${rc}): ${err}")

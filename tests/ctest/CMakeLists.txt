# The test tiers' own check (issue 23): every test CTest knows, the
# discovered GoogleTest cases included, has exactly one tier label (fast or
# slow), the TIMEOUT of its tier and the test environment of
# tests/CMakeLists.txt (OMP_WAIT_POLICY, and in a sanitizer build the
# sanitizer options). It reads `ctest --show-only=json-v1` of this build.
if(NOT DEFINED SEEDDEM_TEST_ENVIRONMENT)
  set(SEEDDEM_TEST_ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
endif()
string(REPLACE ";" "|" _seeddem_env_bars "${SEEDDEM_TEST_ENVIRONMENT}")
add_test(NAME CTest.EveryTestHasATierATimeoutAndTheEnvironment
  COMMAND ${CMAKE_COMMAND} -DCTEST=${CMAKE_CTEST_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
          -DFAST_TIMEOUT=${SEEDDEM_FAST_TEST_TIMEOUT} -DSLOW_TIMEOUT=${SEEDDEM_SLOW_TEST_TIMEOUT}
          "-DENVIRONMENT=${_seeddem_env_bars}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_test_properties.cmake)
set_tests_properties(CTest.EveryTestHasATierATimeoutAndTheEnvironment PROPERTIES
  LABELS "fast;ctest" TIMEOUT ${SEEDDEM_FAST_TEST_TIMEOUT} ENVIRONMENT "${SEEDDEM_TEST_ENVIRONMENT}")

# The install test (issue 24): installs this build into a temporary prefix,
# runs the installed seeddem from another directory, and builds a consumer
# project against it with find_package(seeddem) (install_test.sh says what
# it checks). Fast tier: about 30-60 s on 2 cores, most of it the consumer build.
if(NOT DEFINED SEEDDEM_FAST_TEST_TIMEOUT)
  set(SEEDDEM_FAST_TEST_TIMEOUT 300)
endif()
if(NOT DEFINED SEEDDEM_TEST_ENVIRONMENT)
  set(SEEDDEM_TEST_ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
endif()
add_test(NAME Install.PrefixRunsAndPackage
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR}
          ${CMAKE_CXX_COMPILER} ${CMAKE_GENERATOR} ${PROJECT_SOURCE_DIR})
set_tests_properties(Install.PrefixRunsAndPackage PROPERTIES
  LABELS "fast;install" TIMEOUT ${SEEDDEM_FAST_TEST_TIMEOUT} ENVIRONMENT "${SEEDDEM_TEST_ENVIRONMENT}")

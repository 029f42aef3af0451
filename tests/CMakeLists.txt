find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per library folder; each file in tests/<lib>/ is part of
# it, and each links only its own library (and what that one depends on):
# the dem tests link the dem library alone, the geometry tests geometry and
# dem, the metering tests everything.
#
# Tiers (CTest labels, issue 23): `fast` is every test whose suite name does
# not end in "Slow" (seconds each, about 2.5 min of test time in all);
# `slow` is the statistical tests of calibration and diagnosis (*Slow.*,
# several minutes each). Every test has a TIMEOUT: a hung test fails with
# its name instead of stopping the suite.
#   ctest --test-dir build -j2              all tiers (what CI runs)
#   ctest --test-dir build -j2 -L fast      the fast tier only
set(SEEDDEM_FAST_TEST_TIMEOUT 300 CACHE STRING "CTest TIMEOUT [s] of each fast-tier test")
set(SEEDDEM_SLOW_TEST_TIMEOUT 1800 CACHE STRING "CTest TIMEOUT [s] of each slow-tier test")

# Environment of every test. OMP_WAIT_POLICY=PASSIVE: ctest -j runs several
# test processes at once, and spinning threads of oversubscribed processes
# slow each other down badly. In a sanitizer build (SEEDDEM_SANITIZE=ON, the
# sanitizer tier: docs/reliability.md) also the sanitizer options, which the
# seeddem processes the tests start inherit: UBSan prints the stack of a
# report (the build's -fno-sanitize-recover=undefined makes it abort the
# test), ASan checks the order of static initialisation, and LeakSanitizer
# reads tests/sanitizer/lsan.supp (third-party leaks only, each with its
# reason).
set(SEEDDEM_TEST_ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
if(SEEDDEM_SANITIZE)
  list(APPEND SEEDDEM_TEST_ENVIRONMENT
    "ASAN_OPTIONS=detect_leaks=1:check_initialization_order=1"
    "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1"
    "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizer/lsan.supp")
endif()

# gtest_discover_tests flattens list-valued PROPERTIES: a value "fast;dem"
# becomes two arguments and shifts every name/value pair after it (so LABELS
# was "fast" alone, and TIMEOUT and ENVIRONMENT were lost). Each element of a
# list property is passed as its own pair instead; CTest appends repeated
# LABELS and ENVIRONMENT values. tests/ctest/ checks the result.
set(_seeddem_test_env_pairs "")
foreach(_e IN LISTS SEEDDEM_TEST_ENVIRONMENT)
  list(APPEND _seeddem_test_env_pairs ENVIRONMENT "${_e}")
endforeach()

set(_seeddem_test_lib_dem seeddem::dem)
set(_seeddem_test_lib_geometry seeddem::geometry)
set(_seeddem_test_lib_metering seeddem::metering)

foreach(lib dem geometry metering)
  file(GLOB_RECURSE _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${lib}/*.cpp)
  if(_srcs)
    add_executable(seeddem_${lib}_tests ${_srcs})
    target_link_libraries(seeddem_${lib}_tests PRIVATE ${_seeddem_test_lib_${lib}} GTest::gtest_main seeddem_options)
    target_compile_definitions(seeddem_${lib}_tests PRIVATE
      SEEDDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      SEEDDEM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
    if(lib STREQUAL "metering")
      target_compile_definitions(seeddem_${lib}_tests PRIVATE SEEDDEM_SEEDDEM_EXE="$<TARGET_FILE:seeddem>")
    endif()
    gtest_discover_tests(seeddem_${lib}_tests DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
      TEST_FILTER "-*Slow.*"
      PROPERTIES LABELS fast LABELS ${lib} TIMEOUT ${SEEDDEM_FAST_TEST_TIMEOUT} ${_seeddem_test_env_pairs})
    gtest_discover_tests(seeddem_${lib}_tests DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
      TEST_FILTER "*Slow.*"
      PROPERTIES LABELS slow LABELS ${lib} TIMEOUT ${SEEDDEM_SLOW_TEST_TIMEOUT} ${_seeddem_test_env_pairs})
  endif()
endforeach()

# Every test has a tier label, a TIMEOUT and the environment above (issue 23).
add_subdirectory(ctest)

# cmake --install into a temporary prefix, the installed seeddem, find_package(seeddem) (issue 24).
add_subdirectory(install)

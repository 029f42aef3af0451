find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per library folder; each file in tests/<lib>/ is part of it.
foreach(lib dem geometry metering)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${lib}/*.cpp)
  if(_srcs)
    add_executable(seeddem_${lib}_tests ${_srcs})
    target_link_libraries(seeddem_${lib}_tests PRIVATE seeddem::metering GTest::gtest_main seeddem_options)
    target_compile_definitions(seeddem_${lib}_tests PRIVATE
      SEEDDEM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
      SEEDDEM_SEEDDEM_EXE="$<TARGET_FILE:seeddem>")
    # Passive OpenMP waiting: ctest -j runs several test processes at once, and
    # spinning threads of oversubscribed processes slow each other down badly.
    gtest_discover_tests(seeddem_${lib}_tests DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
      PROPERTIES LABELS ${lib} ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
  endif()
endforeach()

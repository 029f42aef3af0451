# Install rules (included by the top-level CMakeLists.txt):
#   cmake --install build --prefix PREFIX
# gives
#   PREFIX/bin/seeddem, seeddem_bench
#   PREFIX/share/seeddem/metering/params/*.toml, metering/scenarios/*, meshes/...
#       (the source tree's layout: device.toml files name their meshes relative to themselves)
#   PREFIX/include/seeddem/{dem,geometry}/*.hpp
#   PREFIX/lib/libseeddem_dem.a, libseeddem_geometry.a
#   PREFIX/lib/cmake/seeddem/seeddemConfig.cmake (+ version, targets):
#       find_package(seeddem) -> seeddem::dem, seeddem::geometry
# An installed seeddem finds share/seeddem relative to its own path
# (metering/io/DataPath.hpp); nothing installed names the source or build tree.
include(CMakePackageConfigHelpers)

set(SEEDDEM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/seeddem CACHE STRING
    "Where the seeddem CMake package files are installed (relative to the prefix)")
mark_as_advanced(SEEDDEM_INSTALL_CMAKEDIR)

# Executables.
install(TARGETS seeddem RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET seeddem_bench)
  install(TARGETS seeddem_bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# Data a run needs (share/seeddem/, same layout as the source tree).
set(_seeddem_data ${CMAKE_INSTALL_DATADIR}/seeddem)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/metering/params/ DESTINATION ${_seeddem_data}/metering/params
        FILES_MATCHING PATTERN "*.toml")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/metering/scenarios/ DESTINATION ${_seeddem_data}/metering/scenarios)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/meshes/ DESTINATION ${_seeddem_data}/meshes)

# Libraries and public headers.
file(GLOB _seeddem_dem_headers ${PROJECT_SOURCE_DIR}/dem/*.hpp)
file(GLOB _seeddem_geometry_headers ${PROJECT_SOURCE_DIR}/geometry/*.hpp)
install(FILES ${_seeddem_dem_headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/seeddem/dem)
install(FILES ${_seeddem_geometry_headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/seeddem/geometry)
install(TARGETS seeddem_dem seeddem_geometry EXPORT seeddemTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(EXPORT seeddemTargets NAMESPACE seeddem:: DESTINATION ${SEEDDEM_INSTALL_CMAKEDIR})

set(SEEDDEM_PACKAGE_DATA_DIR ${_seeddem_data})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/seeddemConfig.cmake.in
  ${PROJECT_BINARY_DIR}/cmake/seeddemConfig.cmake INSTALL_DESTINATION ${SEEDDEM_INSTALL_CMAKEDIR}
  PATH_VARS SEEDDEM_PACKAGE_DATA_DIR)
# 0.x: a minor version may change the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/seeddemConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake/seeddemConfig.cmake ${PROJECT_BINARY_DIR}/cmake/seeddemConfigVersion.cmake
        DESTINATION ${SEEDDEM_INSTALL_CMAKEDIR})

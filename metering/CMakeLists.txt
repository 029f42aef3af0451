find_package(HDF5 REQUIRED COMPONENTS CXX)

# Where an installed seeddem finds its data, relative to the folder of the
# executable: bin/ -> ../share/seeddem with the default install dirs. Relative,
# so that the installed tree can be moved (cmake --install --prefix anywhere).
if(IS_ABSOLUTE "${CMAKE_INSTALL_BINDIR}" OR IS_ABSOLUTE "${CMAKE_INSTALL_DATADIR}")
  file(RELATIVE_PATH SEEDDEM_INSTALL_DATA_REL "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_DATADIR}/seeddem")
else()
  file(RELATIVE_PATH SEEDDEM_INSTALL_DATA_REL "/prefix/${CMAKE_INSTALL_BINDIR}" "/prefix/${CMAKE_INSTALL_DATADIR}/seeddem")
endif()
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(PNG REQUIRED)

# One folder per part of the experiment layer (docs/architecture.md):
# experiment/ (records, checkpoints, seed population), scenario/ (`seeddem
# run`), repose/, seedbox/, calibration/, diagnosis/, stats/, io/, plot/,
# app/ (one file per subcommand).
file(GLOB SEEDDEM_METERING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(part app calibration diagnosis experiment io plot repose scenario seedbox stats)
  file(GLOB _part_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/*.cpp)
  list(APPEND SEEDDEM_METERING_SOURCES ${_part_sources})
endforeach()
list(REMOVE_ITEM SEEDDEM_METERING_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/bench.cpp)
add_library(seeddem_metering STATIC ${SEEDDEM_METERING_SOURCES})
add_library(seeddem::metering ALIAS seeddem_metering)
target_include_directories(seeddem_metering PUBLIC ${PROJECT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(seeddem_metering
  PUBLIC seeddem::geometry seeddem::dem ${HDF5_LIBRARIES} ${HDF5_CXX_LIBRARIES}
         tomlplusplus::tomlplusplus spdlog::spdlog nlohmann_json::nlohmann_json PNG::PNG
  PRIVATE seeddem_options)
# SEEDDEM_SOURCE_DIR / SEEDDEM_BUILD_DIR: only metering/io/DataPath.cpp reads
# them, for an executable that runs inside this build tree (an installed one
# finds its data relative to itself; docs/usage.md, "Data files"). Public for
# the tests, which read the source tree's files by this name.
target_compile_definitions(seeddem_metering PUBLIC ${HDF5_DEFINITIONS}
  SEEDDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PRIVATE SEEDDEM_VERSION="${PROJECT_VERSION}" SEEDDEM_BUILD_DIR="${PROJECT_BINARY_DIR}"
          SEEDDEM_INSTALL_DATA_REL="${SEEDDEM_INSTALL_DATA_REL}")

# The git commit of the build, for the run records (metering/Version.cpp):
# regenerated at every build, rewritten only when it changes.
set(SEEDDEM_GIT_HEADER ${CMAKE_BINARY_DIR}/generated/seeddem_git.hpp)
add_custom_target(seeddem_git_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${SEEDDEM_GIT_HEADER}
          -P ${PROJECT_SOURCE_DIR}/cmake/WriteGitVersion.cmake
  BYPRODUCTS ${SEEDDEM_GIT_HEADER}
  COMMENT "seeddem: git version" VERBATIM)
add_dependencies(seeddem_metering seeddem_git_version)
target_include_directories(seeddem_metering PRIVATE ${CMAKE_BINARY_DIR}/generated)

add_executable(seeddem main.cpp)
target_link_libraries(seeddem PRIVATE seeddem::metering CLI11::CLI11 seeddem_options)

if(SEEDDEM_BUILD_BENCHMARKS)
  add_executable(seeddem_bench bench.cpp)
  target_link_libraries(seeddem_bench PRIVATE seeddem::metering seeddem_options)
endif()

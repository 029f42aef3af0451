cmake_minimum_required(VERSION 3.20)
project(seeddem VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SEEDDEM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SEEDDEM_BUILD_BENCHMARKS "Build the benchmark executable" ON)
option(SEEDDEM_WERROR "Treat warnings as errors (CI)" OFF)
option(SEEDDEM_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(SEEDDEM_NATIVE "Compile for the host CPU (-march=native)" OFF)

include(GNUInstallDirs)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)

# Common compile settings for every seeddem target.
add_library(seeddem_options INTERFACE)
target_compile_options(seeddem_options INTERFACE -Wall -Wextra -Wpedantic)
if(SEEDDEM_WERROR)
  target_compile_options(seeddem_options INTERFACE -Werror)
endif()
# Sanitizer tier (issue 23, docs/reliability.md): AddressSanitizer (with
# LeakSanitizer) and UndefinedBehaviorSanitizer; -fno-sanitize-recover makes
# a UB report abort the process, so the test fails instead of printing and
# passing. Build it without SEEDDEM_WERROR: GCC recommends against combining
# -Werror with sanitizers (GCC 12 gives false -Wmaybe-uninitialized in
# <regex> under -fsanitize=address); the Release build is the warnings gate.
set(SEEDDEM_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined)
if(SEEDDEM_SANITIZE)
  target_compile_options(seeddem_options INTERFACE ${SEEDDEM_SANITIZE_FLAGS} -fno-omit-frame-pointer)
  target_link_options(seeddem_options INTERFACE ${SEEDDEM_SANITIZE_FLAGS})
endif()
if(SEEDDEM_NATIVE)
  target_compile_options(seeddem_options INTERFACE -march=native)
endif()

add_subdirectory(dem)
add_subdirectory(geometry)
add_subdirectory(metering)

# cmake --install: the executables, the data files, the dem/geometry
# libraries with their headers and a CMake package config (README, "Install").
include(cmake/SeeddemInstall.cmake)

if(SEEDDEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

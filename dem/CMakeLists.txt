file(GLOB SEEDDEM_DEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(seeddem_dem STATIC ${SEEDDEM_DEM_SOURCES})
add_library(seeddem::dem ALIAS seeddem_dem)
# Installed as seeddem::dem (cmake/SeeddemInstall.cmake): headers in
# include/seeddem/dem/, so that `#include "dem/Simulation.hpp"` reads the same
# in the build tree and for a find_package(seeddem) consumer.
set_target_properties(seeddem_dem PROPERTIES EXPORT_NAME dem)
target_include_directories(seeddem_dem PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/seeddem>)
target_link_libraries(seeddem_dem PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX PRIVATE $<BUILD_INTERFACE:seeddem_options>)
# A sanitizer build's static library calls into the sanitizer runtimes, so
# whoever links it (the tests, seeddem, a find_package(seeddem) consumer of
# an installed sanitizer build) links them too.
if(SEEDDEM_SANITIZE)
  target_link_options(seeddem_dem INTERFACE ${SEEDDEM_SANITIZE_FLAGS})
endif()

find_package(assimp REQUIRED)

# Bullet: the Debian -float64 build (BulletCollision-float64, LinearMath-float64),
# compiled with BT_USE_DOUBLE_PRECISION so that btScalar == double like every
# other seeddem quantity: the BVH boxes are then exactly the double triangle
# boxes, and the Bullet broadphase returns the same candidates as the
# brute-force reference. CMake's FindBullet would pick the float libraries
# (and Dynamics/SoftBody, which we do not use); mixing the two builds in one
# binary is an ABI error, so only geometry/ links Bullet, privately, and no
# public header includes a Bullet header. MeshWall.cpp holds a link-time guard.
find_path(SEEDDEM_BULLET_INCLUDE_DIR btBulletCollisionCommon.h PATH_SUFFIXES bullet REQUIRED)
find_library(SEEDDEM_BULLET_COLLISION_F64 NAMES BulletCollision-float64 REQUIRED)
find_library(SEEDDEM_BULLET_LINEARMATH_F64 NAMES LinearMath-float64 REQUIRED)
add_library(seeddem_bullet64 INTERFACE)
target_include_directories(seeddem_bullet64 SYSTEM INTERFACE ${SEEDDEM_BULLET_INCLUDE_DIR})
target_compile_definitions(seeddem_bullet64 INTERFACE BT_USE_DOUBLE_PRECISION)
target_link_libraries(seeddem_bullet64 INTERFACE ${SEEDDEM_BULLET_COLLISION_F64} ${SEEDDEM_BULLET_LINEARMATH_F64})

file(GLOB SEEDDEM_GEOMETRY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(SEEDDEM_GEOMETRY_SOURCES)
  add_library(seeddem_geometry STATIC ${SEEDDEM_GEOMETRY_SOURCES})
else()
  add_library(seeddem_geometry INTERFACE)
endif()
add_library(seeddem::geometry ALIAS seeddem_geometry)
if(SEEDDEM_GEOMETRY_SOURCES)
  # Installed as seeddem::geometry (cmake/SeeddemInstall.cmake), headers in include/seeddem/geometry/.
  # Bullet is private (no public header includes it), but a static library's
  # consumer links it: in the build tree through seeddem_bullet64, installed
  # through seeddem::bullet64, which seeddemConfig.cmake defines from the
  # float64 libraries it finds on the consumer's system.
  set_target_properties(seeddem_geometry PROPERTIES EXPORT_NAME geometry)
  target_include_directories(seeddem_geometry PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                     $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/seeddem>)
  target_link_libraries(seeddem_geometry PUBLIC seeddem::dem assimp::assimp
                        PRIVATE $<BUILD_INTERFACE:seeddem_bullet64> $<BUILD_INTERFACE:seeddem_options>)
  target_link_libraries(seeddem_geometry INTERFACE $<INSTALL_INTERFACE:$<LINK_ONLY:seeddem::bullet64>>)

  # Regenerates meshes/ from the generator defaults:
  #   seeddem_generate_meshes [<meshes-dir>]   (default: the source tree's meshes/)
  add_executable(seeddem_generate_meshes tools/generate_meshes.cpp)
  target_link_libraries(seeddem_generate_meshes PRIVATE seeddem_geometry seeddem_options)
  target_compile_definitions(seeddem_generate_meshes PRIVATE SEEDDEM_MESHES_DIR="${PROJECT_SOURCE_DIR}/meshes")

  # contacts() cost, Bullet vs brute force (docs/geometry.md, "Costs").
  add_executable(seeddem_mesh_bench tools/mesh_bench.cpp)
  target_link_libraries(seeddem_mesh_bench PRIVATE seeddem_geometry seeddem_options)
else()
  target_link_libraries(seeddem_geometry INTERFACE seeddem::dem)
endif()

# Debian's BulletConfig.cmake lists BulletInverseDynamics, which Debian does not ship, so we import
# the three libraries the plant needs ourselves: the double-precision (float64) build throughout.
find_path(OMNITUNE_BULLET_INCLUDE_DIR btBulletDynamicsCommon.h PATH_SUFFIXES bullet REQUIRED)
foreach(lib LinearMath BulletCollision BulletDynamics)
  find_library(OMNITUNE_BULLET_${lib} NAMES ${lib}-float64 REQUIRED)
endforeach()
if(NOT TARGET omnitune_bullet)
  add_library(omnitune_bullet INTERFACE IMPORTED)
  target_include_directories(omnitune_bullet SYSTEM INTERFACE "${OMNITUNE_BULLET_INCLUDE_DIR}")
  target_compile_definitions(omnitune_bullet INTERFACE BT_USE_DOUBLE_PRECISION)
  # Link order matters for static archives: dynamics, then collision, then the maths.
  target_link_libraries(omnitune_bullet INTERFACE
    "${OMNITUNE_BULLET_BulletDynamics}" "${OMNITUNE_BULLET_BulletCollision}" "${OMNITUNE_BULLET_LinearMath}")
endif()
message(STATUS "omnitune: Bullet (double precision) from ${OMNITUNE_BULLET_INCLUDE_DIR}")

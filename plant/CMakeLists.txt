# omnitune::plant
file(GLOB OMNITUNE_PLANT_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc")
# The Bullet plant is a module loaded on first use (bullet_module.cc), not part of the library.
list(REMOVE_ITEM OMNITUNE_PLANT_SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/src/bullet_plant.cc")
add_library(omnitune_plant STATIC ${OMNITUNE_PLANT_SOURCES})
add_library(omnitune::plant ALIAS omnitune_plant)
target_include_directories(omnitune_plant PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                       PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
omnitune_set_warnings(omnitune_plant)
omnitune_unity_build(omnitune_plant ALONE src/simulate.cc)
target_link_libraries(omnitune_plant
  PUBLIC omnitune::control
  PRIVATE omnitune::common yaml-cpp fmt::fmt Eigen3::Eigen)

# libomnitune_physics.so: the Bullet plant and, linked in, the parts of the library it uses (the
# robot description). Beside the executables in the build tree, in <libdir>/omnitune installed.
add_library(omnitune_physics MODULE src/bullet_plant.cc)
target_include_directories(omnitune_physics PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(omnitune_physics PRIVATE omnitune_plant omnitune_bullet Eigen3::Eigen)
omnitune_module_properties(omnitune_physics)
install(TARGETS omnitune_physics LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/omnitune)

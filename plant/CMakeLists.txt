# omnitune::plant
file(GLOB OMNITUNE_PLANT_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc")
add_library(omnitune_plant STATIC ${OMNITUNE_PLANT_SOURCES})
add_library(omnitune::plant ALIAS omnitune_plant)
target_include_directories(omnitune_plant PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                       PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
omnitune_set_warnings(omnitune_plant)
target_link_libraries(omnitune_plant
  PUBLIC omnitune::control
  PRIVATE omnitune::common omnitune_bullet yaml-cpp fmt::fmt Eigen3::Eigen)

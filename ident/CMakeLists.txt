# omnitune::ident: dataset manifests, log reading, step-response and dead-zone identification.
file(GLOB OMNITUNE_IDENT_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc")
add_library(omnitune_ident STATIC ${OMNITUNE_IDENT_SOURCES})
add_library(omnitune::ident ALIAS omnitune_ident)
target_include_directories(omnitune_ident PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                          PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(omnitune_ident
  PUBLIC omnitune::control
  PRIVATE omnitune::common Ceres::ceres yaml-cpp muparser::muparser nlohmann_json::nlohmann_json fmt::fmt PkgConfig::PLPLOT)
omnitune_set_warnings(omnitune_ident)

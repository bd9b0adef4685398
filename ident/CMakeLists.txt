# omnitune::ident: dataset manifests, log reading, step-response and dead-zone identification.
file(GLOB OMNITUNE_IDENT_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc")
# The PLplot drawing is a module loaded on first use (plot_module.cc), not part of the library.
list(REMOVE_ITEM OMNITUNE_IDENT_SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/src/plot.cc")
add_library(omnitune_ident STATIC ${OMNITUNE_IDENT_SOURCES})
add_library(omnitune::ident ALIAS omnitune_ident)
target_include_directories(omnitune_ident PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                          PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(omnitune_ident
  PUBLIC omnitune::control
  PRIVATE omnitune::common Ceres::ceres yaml-cpp muparser::muparser nlohmann_json::nlohmann_json fmt::fmt)
omnitune_set_warnings(omnitune_ident)

# libomnitune_plot.so: PLplot behind WritePlot / WritePlotGrid. Beside the executables in the
# build tree, in <libdir>/omnitune installed.
add_library(omnitune_plot MODULE src/plot.cc)
target_include_directories(omnitune_plot PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(omnitune_plot PRIVATE omnitune::control PkgConfig::PLPLOT)
omnitune_module_properties(omnitune_plot)
install(TARGETS omnitune_plot LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/omnitune)

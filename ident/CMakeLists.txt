# omnitune::ident: dataset manifests, log reading, step-response and dead-zone identification.
file(GLOB OMNITUNE_IDENT_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc")
# The PLplot drawing and the passes through Ceres' solver are modules loaded on first use
# (plot_module.cc, step_fit.cc and response_fit.cc call them), not part of the library.
list(REMOVE_ITEM OMNITUNE_IDENT_SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/src/plot.cc"
     "${CMAKE_CURRENT_SOURCE_DIR}/src/step_fit_problem.cc" "${CMAKE_CURRENT_SOURCE_DIR}/src/response_fit_problem.cc")
add_library(omnitune_ident STATIC ${OMNITUNE_IDENT_SOURCES})
add_library(omnitune::ident ALIAS omnitune_ident)
target_include_directories(omnitune_ident PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                          PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(omnitune_ident
  PUBLIC omnitune::control omnitune::common
  PRIVATE yaml-cpp muparser::muparser nlohmann_json::nlohmann_json fmt::fmt Eigen3::Eigen PkgConfig::RE2
          BZip2::BZip2 PkgConfig::LZ4)
omnitune_set_warnings(omnitune_ident)
# The readers below have their own file-local Fail / Where helpers.
omnitune_unity_build(omnitune_ident ALONE src/csv.cc src/bag_reader.cc src/bag_manifest.cc)
# The library uses only ceres/tiny_solver.h, a header over Eigen alone (in the system include
# folder with the rest of Ceres' headers): it does not link Ceres, so a program that never needs a
# ceres::Problem maps neither Ceres' solver nor its libraries (SuiteSparse, BLAS, LAPACK, glog).

# libomnitune_fit.so: the step fit's passes through a ceres::Problem and the closed-loop response
# fit (ceres::Problem, ceres::Covariance), with Ceres linked in.
add_library(omnitune_fit MODULE src/step_fit_problem.cc src/response_fit_problem.cc)
target_include_directories(omnitune_fit PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(omnitune_fit PRIVATE omnitune_ident omnitune::common Ceres::ceres)
omnitune_module_properties(omnitune_fit)
install(TARGETS omnitune_fit LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/omnitune)

# libomnitune_plot.so: PLplot behind WritePlot / WritePlotGrid. Beside the executables in the
# build tree, in <libdir>/omnitune installed.
add_library(omnitune_plot MODULE src/plot.cc)
target_include_directories(omnitune_plot PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(omnitune_plot PRIVATE omnitune::control PkgConfig::PLPLOT)
omnitune_module_properties(omnitune_plot)
install(TARGETS omnitune_plot LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/omnitune)

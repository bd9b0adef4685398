# omnitune::evaluation: what judges a controller rather than designs it: closed-loop validation
# runs on a plant, sweeps, auto-tuning (NLopt), scoring recorded runs, calibration of the plant
# against them (loop and physics: the physics fit uses ceres/tiny_solver.h, a header over Eigen in
# the system include folder, so the library links no Ceres), Monte-Carlo draws, and the figures.
file(GLOB OMNITUNE_EVALUATION_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc")
add_library(omnitune_evaluation STATIC ${OMNITUNE_EVALUATION_SOURCES})
add_library(omnitune::evaluation ALIAS omnitune_evaluation)
target_include_directories(omnitune_evaluation PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
omnitune_set_warnings(omnitune_evaluation)
omnitune_unity_build(omnitune_evaluation)
target_link_libraries(omnitune_evaluation
  PUBLIC omnitune::tuning omnitune::control omnitune::trajectory omnitune::common omnitune::ident omnitune::plant
  PRIVATE Threads::Threads NLopt::nlopt fmt::fmt Eigen3::Eigen)

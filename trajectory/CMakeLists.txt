# omnitune::trajectory: the reference trajectories (the paper's square, square with heading
# changes and eight), generated on Eigen and omnitune::control alone, so that a robot runtime
# (the ROS 1 node) links control and trajectory without the tuning chain.
file(GLOB OMNITUNE_TRAJECTORY_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc")
add_library(omnitune_trajectory ${OMNITUNE_TRAJECTORY_SOURCES})
add_library(omnitune::trajectory ALIAS omnitune_trajectory)
set_target_properties(omnitune_trajectory PROPERTIES EXPORT_NAME trajectory)
target_include_directories(omnitune_trajectory PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(omnitune_trajectory PUBLIC omnitune::control)
omnitune_set_warnings(omnitune_trajectory)

install(TARGETS omnitune_trajectory EXPORT omnituneTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

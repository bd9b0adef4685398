# omnitune::control: the runtime that goes on the robot. Eigen only, no other module.
file(GLOB OMNITUNE_CONTROL_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc")
add_library(omnitune_control ${OMNITUNE_CONTROL_SOURCES})
add_library(omnitune::control ALIAS omnitune_control)
set_target_properties(omnitune_control PROPERTIES EXPORT_NAME control)
target_include_directories(omnitune_control PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(omnitune_control PUBLIC Eigen3::Eigen)
target_compile_features(omnitune_control PUBLIC cxx_std_17)
omnitune_set_warnings(omnitune_control)
omnitune_unity_build(omnitune_control)

install(TARGETS omnitune_control EXPORT omnituneTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

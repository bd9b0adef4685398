# omnitune_ros1_node: built when Debian's ROS 1 is found (roscpp from libroscpp-dev; the message
# headers of libnav-msgs-dev, libgeometry-msgs-dev, libstd-msgs-dev, libstd-srvs-dev,
# libdiagnostic-msgs-dev). The message packages' CMake
# configs need catkin's genmsg, so only their (header-only) messages are looked up.
find_package(roscpp CONFIG QUIET)
find_path(OMNITUNE_ROS1_MSGS_DIR nav_msgs/Odometry.h)
find_path(OMNITUNE_ROS1_GEOMETRY_DIR geometry_msgs/Twist.h)
find_path(OMNITUNE_ROS1_STD_DIR std_msgs/Float64MultiArray.h)
find_path(OMNITUNE_ROS1_SRVS_DIR std_srvs/Trigger.h)
find_path(OMNITUNE_ROS1_DIAGNOSTIC_DIR diagnostic_msgs/DiagnosticArray.h)
if(NOT (roscpp_FOUND AND OMNITUNE_ROS1_MSGS_DIR AND OMNITUNE_ROS1_GEOMETRY_DIR AND OMNITUNE_ROS1_STD_DIR
        AND OMNITUNE_ROS1_SRVS_DIR AND OMNITUNE_ROS1_DIAGNOSTIC_DIR))
  message(STATUS "omnitune: ROS 1 not found (libroscpp-dev, libnav-msgs-dev, libstd-srvs-dev, libdiagnostic-msgs-dev, ...): no omnitune_ros1_node")
  return()
endif()
add_library(omnitune_ros1 INTERFACE)
target_include_directories(omnitune_ros1 SYSTEM INTERFACE ${roscpp_INCLUDE_DIRS} ${OMNITUNE_ROS1_MSGS_DIR}
                           ${OMNITUNE_ROS1_GEOMETRY_DIR} ${OMNITUNE_ROS1_STD_DIR} ${OMNITUNE_ROS1_SRVS_DIR}
                           ${OMNITUNE_ROS1_DIAGNOSTIC_DIR})
target_include_directories(omnitune_ros1 INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(omnitune_ros1 INTERFACE ${roscpp_LIBRARIES})
add_executable(omnitune_ros1_node ros1_node.cc ros1_player.cc)
target_link_libraries(omnitune_ros1_node PRIVATE omnitune::control omnitune::trajectory omnitune::plant omnitune::common
                      omnitune_ros1)
omnitune_set_warnings(omnitune_ros1_node)
# omnitune_ros1_sim: the simulated robot behind topics, in lock step with /clock (ros1_sim.cc).
find_path(OMNITUNE_ROS1_ROSGRAPH_DIR rosgraph_msgs/Clock.h)
add_executable(omnitune_ros1_sim ros1_sim.cc)
target_include_directories(omnitune_ros1_sim SYSTEM PRIVATE ${OMNITUNE_ROS1_ROSGRAPH_DIR})
target_link_libraries(omnitune_ros1_sim PRIVATE omnitune::plant omnitune::control omnitune_ros1)
omnitune_set_warnings(omnitune_ros1_sim)
install(TARGETS omnitune_ros1_node omnitune_ros1_sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT ros1)
set(OMNITUNE_HAVE_ROS1 ON PARENT_SCOPE)
message(STATUS "omnitune: ROS 1 found (roscpp ${roscpp_VERSION}): building omnitune_ros1_node")

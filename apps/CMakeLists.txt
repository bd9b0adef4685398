# Thin command-line front end: parse arguments, read files, call the libraries, print.
file(GLOB OMNITUNE_APP_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cc")
add_library(omnitune_app STATIC common.cc score_json.cc ${OMNITUNE_APP_SOURCES})
target_include_directories(omnitune_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(omnitune_app PUBLIC OMNITUNE_VERSION="${PROJECT_VERSION}")
target_link_libraries(omnitune_app PUBLIC
  omnitune::control omnitune::common omnitune::ident omnitune::tuning omnitune::plant
  CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json yaml-cpp)
omnitune_set_warnings(omnitune_app)

add_executable(omnitune main.cc)
target_link_libraries(omnitune PRIVATE omnitune_app)
omnitune_set_warnings(omnitune)
install(TARGETS omnitune RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(OMNITUNE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB OMNITUNE_BENCH_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cc")
  add_executable(omnitune_bench ${OMNITUNE_BENCH_SOURCES})
  target_link_libraries(omnitune_bench PRIVATE omnitune_app benchmark::benchmark benchmark::benchmark_main)
  omnitune_set_warnings(omnitune_bench)
endif()

# The ROS 1 node (component `ros1`): built when Debian's ROS 1 is found (roscpp from
# libroscpp-dev; the message headers of libnav-msgs-dev, libgeometry-msgs-dev, libstd-msgs-dev).
# The message packages' CMake configs need catkin's genmsg, so only their headers are looked up.
option(OMNITUNE_ROS1 "Build omnitune_ros1_node when ROS 1 (roscpp) is found" ON)
set(OMNITUNE_HAVE_ROS1 OFF PARENT_SCOPE)
if(OMNITUNE_ROS1)
  find_package(roscpp CONFIG QUIET)
  find_path(OMNITUNE_ROS1_MSGS_DIR nav_msgs/Odometry.h)
  find_path(OMNITUNE_ROS1_GEOMETRY_DIR geometry_msgs/Twist.h)
  find_path(OMNITUNE_ROS1_STD_DIR std_msgs/Float64MultiArray.h)
  if(roscpp_FOUND AND OMNITUNE_ROS1_MSGS_DIR AND OMNITUNE_ROS1_GEOMETRY_DIR AND OMNITUNE_ROS1_STD_DIR)
    add_library(omnitune_ros1 INTERFACE)
    target_include_directories(omnitune_ros1 SYSTEM INTERFACE ${roscpp_INCLUDE_DIRS} ${OMNITUNE_ROS1_MSGS_DIR}
                               ${OMNITUNE_ROS1_GEOMETRY_DIR} ${OMNITUNE_ROS1_STD_DIR})
    target_link_libraries(omnitune_ros1 INTERFACE ${roscpp_LIBRARIES})
    target_include_directories(omnitune_ros1 INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/ros1)
    add_executable(omnitune_ros1_node ros1/ros1_node.cc)
    target_link_libraries(omnitune_ros1_node PRIVATE omnitune::control omnitune::tuning omnitune_ros1)
    omnitune_set_warnings(omnitune_ros1_node)
    install(TARGETS omnitune_ros1_node RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT ros1)
    set(OMNITUNE_HAVE_ROS1 ON PARENT_SCOPE)
    message(STATUS "omnitune: ROS 1 found (roscpp ${roscpp_VERSION}): building omnitune_ros1_node")
  else()
    message(STATUS "omnitune: ROS 1 not found (libroscpp-dev, libnav-msgs-dev, ...): no omnitune_ros1_node")
  endif()
endif()

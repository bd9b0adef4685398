# The command line: binds the options of every subcommand and calls the workflow.
file(GLOB OMNITUNE_APP_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cc")
add_library(omnitune_app STATIC common.cc options.cc ${OMNITUNE_APP_SOURCES})
target_include_directories(omnitune_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(omnitune_app PUBLIC OMNITUNE_VERSION="${PROJECT_VERSION}")
target_link_libraries(omnitune_app PUBLIC
  omnitune::workflow omnitune::control omnitune::common omnitune::ident omnitune::tuning omnitune::evaluation
  omnitune::plant CLI11::CLI11 fmt::fmt)
omnitune_set_warnings(omnitune_app)
# The front end only parses options; -O2 instead of the Release -O3 shortens the first build.
target_compile_options(omnitune_app PRIVATE $<$<CONFIG:Release>:-O2>)
omnitune_unity_build(omnitune_app)
# The modules loaded on demand are built with anything that links the front end.
add_dependencies(omnitune_app omnitune_physics omnitune_plot omnitune_fit)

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
  omnitune_unity_build(omnitune_bench)
endif()

# The ROS 1 node (component `ros1`), in its own directory: catkin's CMake files add compile
# definitions to the directory that finds them.
option(OMNITUNE_ROS1 "Build omnitune_ros1_node when ROS 1 (roscpp) is found" ON)
set(OMNITUNE_HAVE_ROS1 OFF)
if(OMNITUNE_ROS1)
  add_subdirectory(ros1)
endif()
set(OMNITUNE_HAVE_ROS1 ${OMNITUNE_HAVE_ROS1} PARENT_SCOPE)

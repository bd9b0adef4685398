# Checks shared by every reader of untrusted input: bounded, escaped excerpts for messages,
# path checks, and YAML / JSON documents walked without recursion on their depth; the worker
# pool (ParallelFor) of the fits and simulations.
file(GLOB OMNITUNE_COMMON_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc")
add_library(omnitune_common STATIC ${OMNITUNE_COMMON_SOURCES})
add_library(omnitune::common ALIAS omnitune_common)
target_include_directories(omnitune_common PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(omnitune_common PUBLIC yaml-cpp nlohmann_json::nlohmann_json PRIVATE Threads::Threads)
omnitune_set_warnings(omnitune_common)

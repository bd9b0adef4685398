# Checks shared by every reader of untrusted input: bounded, escaped excerpts for messages,
# path checks, and YAML / JSON documents walked without recursion on their depth; the worker
# pool (ParallelFor) of the fits and simulations.
file(GLOB OMNITUNE_COMMON_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc")
add_library(omnitune_common STATIC ${OMNITUNE_COMMON_SOURCES})
omnitune_unity_build(omnitune_common)
add_library(omnitune::common ALIAS omnitune_common)
target_include_directories(omnitune_common PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(omnitune_common PUBLIC yaml-cpp nlohmann_json::nlohmann_json PRIVATE Threads::Threads fmt::fmt ${CMAKE_DL_LIBS})
omnitune_set_warnings(omnitune_common)
# The installed modules' folder relative to the installed executables (module.cc).
file(RELATIVE_PATH OMNITUNE_MODULE_RELDIR "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_LIBDIR}/omnitune")
set_property(SOURCE src/module.cc APPEND PROPERTY COMPILE_DEFINITIONS OMNITUNE_MODULE_RELDIR="${OMNITUNE_MODULE_RELDIR}")

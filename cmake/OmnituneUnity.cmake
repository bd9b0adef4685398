# Unity batches for the project's libraries and command line: a batch of a few source files is
# compiled as one unit, so the heavy headers (the C++ library, Eigen, nlohmann/json, CLI11,
# yaml-cpp) are parsed, and their inline functions instantiated and optimised, once per batch
# instead of once per file. The first build is the one this shortens (docs/building.md has the
# figures); an edit recompiles the file's whole batch, so OMNITUNE_UNITY_BUILD=OFF may suit a long
# editing session better.
#
# File-local names must therefore be unique within a target: two sources that both define, say, a
# helper Fail() in an anonymous namespace cannot share a batch. Such a source is listed as ALONE
# and compiled by itself.
option(OMNITUNE_UNITY_BUILD "Build the libraries and the command line in unity batches (a shorter first build)" ON)

function(omnitune_unity_build target)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "ALONE")
  if(NOT OMNITUNE_UNITY_BUILD)
    return()
  endif()
  set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
  foreach(source IN LISTS arg_ALONE)
    set_source_files_properties("${source}" TARGET_DIRECTORY ${target} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
  endforeach()
endfunction()

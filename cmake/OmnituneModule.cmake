# Shared modules loaded on demand (omnitune/common/module.h): built beside the executables, only
# their entry points exported (the static libraries linked into them stay hidden and bind
# inside the module), every symbol resolved at link time.
function(omnitune_module_properties target)
  set_target_properties(${target} PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin"
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  target_link_options(${target} PRIVATE -Wl,--exclude-libs,ALL -Wl,-Bsymbolic)
  if(NOT OMNITUNE_SANITIZE)
    target_link_options(${target} PRIVATE -Wl,--no-undefined)
  endif()
  omnitune_set_warnings(${target})
endfunction()

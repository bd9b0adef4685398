# Strict warnings for project targets only; dependencies come in as SYSTEM includes.
function(omnitune_set_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wold-style-cast
    -Wnon-virtual-dtor -Woverloaded-virtual -Wdouble-promotion)
  if(OMNITUNE_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

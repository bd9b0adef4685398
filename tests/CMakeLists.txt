# One gtest executable per module (tests/<module>/*.cc), plus the command-line tests.
include(GoogleTest)

add_library(omnitune_testing INTERFACE)
target_include_directories(omnitune_testing INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(omnitune_testing INTERFACE
  OMNITUNE_BIN="$<TARGET_FILE:omnitune>"
  OMNITUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(omnitune_testing INTERFACE GTest::gtest GTest::gmock GTest::gtest_main)

function(omnitune_module_tests module)
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cc")
  if(NOT sources)
    return()
  endif()
  add_executable(omnitune_${module}_tests ${sources})
  target_link_libraries(omnitune_${module}_tests PRIVATE omnitune_testing ${ARGN})
  omnitune_set_warnings(omnitune_${module}_tests)
  add_dependencies(omnitune_${module}_tests omnitune)
  gtest_discover_tests(omnitune_${module}_tests DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
endfunction()

omnitune_module_tests(control omnitune::control)
omnitune_module_tests(common omnitune::common)
omnitune_module_tests(ident omnitune::ident yaml-cpp nlohmann_json::nlohmann_json)
omnitune_module_tests(tuning omnitune::tuning omnitune::ident yaml-cpp nlohmann_json::nlohmann_json)
omnitune_module_tests(plant omnitune::plant omnitune::ident yaml-cpp)
omnitune_module_tests(apps omnitune_app nlohmann_json::nlohmann_json yaml-cpp)

# An outside project that finds the installed package and links omnitune::control alone.
add_test(NAME consumer_find_package
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer -DSANITIZE=${OMNITUNE_SANITIZE}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)

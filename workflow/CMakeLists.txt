# omnitune::workflow: the steps of the chain (ident, deadzone, tune, score, calibrate, validate,
# sweep, export) as functions with typed results, the commands built from them, the documents
# they write (validation, sweep, score, calibration, prediction, Monte-Carlo, fleet, pipeline,
# the report), the one shard/merge mechanism, and the pipeline. nlohmann/json stays inside: the
# public headers hand documents out as text.
file(GLOB OMNITUNE_WORKFLOW_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc")
add_library(omnitune_workflow STATIC ${OMNITUNE_WORKFLOW_SOURCES})
add_library(omnitune::workflow ALIAS omnitune_workflow)
target_include_directories(omnitune_workflow PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                         PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(omnitune_workflow PRIVATE OMNITUNE_VERSION="${PROJECT_VERSION}")
omnitune_set_warnings(omnitune_workflow)
# Documents and tables: -O2 instead of the Release -O3 shortens the first build.
target_compile_options(omnitune_workflow PRIVATE $<$<CONFIG:Release>:-O2>)
omnitune_unity_build(omnitune_workflow)
target_link_libraries(omnitune_workflow
  PUBLIC omnitune::evaluation omnitune::tuning omnitune::plant omnitune::ident omnitune::trajectory omnitune::control
         omnitune::common
  PRIVATE Threads::Threads fmt::fmt nlohmann_json::nlohmann_json yaml-cpp)
# report.html's chart script (workflow/src/report_charts.js) as a string constant, read at
# configure time and again whenever the script changes.
file(READ "${CMAKE_CURRENT_SOURCE_DIR}/src/report_charts.js" OMNITUNE_REPORT_CHARTS_JS)
string(FIND "${OMNITUNE_REPORT_CHARTS_JS}" ")omnitune_js\"" OMNITUNE_JS_DELIMITER)
if(NOT OMNITUNE_JS_DELIMITER EQUAL -1)
  message(FATAL_ERROR "report_charts.js contains the raw-string delimiter )omnitune_js\"")
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/report_charts.js")
file(CONFIGURE OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/generated/report_charts_js.h"
     CONTENT "#pragma once\n// Generated from workflow/src/report_charts.js by workflow/CMakeLists.txt.\nnamespace omnitune::workflow {\ninline constexpr const char* kReportChartsJs = R\"omnitune_js(@OMNITUNE_REPORT_CHARTS_JS@)omnitune_js\";\n}  // namespace omnitune::workflow\n"
     @ONLY)
target_include_directories(omnitune_workflow PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/generated")

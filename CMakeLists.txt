cmake_minimum_required(VERSION 3.20)
project(omnitune VERSION 0.1.0 DESCRIPTION "From logged step experiments to validated omni-robot controller gains"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(OMNITUNE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(OMNITUNE_WERROR "Treat warnings on project targets as errors" OFF)
option(OMNITUNE_BUILD_TESTS "Build the test suite" ON)
option(OMNITUNE_BUILD_BENCH "Build the benchmark binary" ON)
option(OMNITUNE_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; implies the sanitizers)" OFF)
option(OMNITUNE_CONTROL_ONLY "Build only the Eigen-only runtime library omnitune::control" OFF)
# The sanitizers OMNITUNE_SANITIZE (and OMNITUNE_FUZZ) build with. The default, ASan + UBSan, is
# what CI runs; "undefined" alone runs the fuzz targets several times faster, for long local
# campaigns (scripts/fuzz-campaign).
set(OMNITUNE_SANITIZERS "address,undefined" CACHE STRING "Comma-separated -fsanitize= list for OMNITUNE_SANITIZE")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(OmnituneWarnings)
include(OmnituneModule)
include(OmnituneUnity)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")

if(OMNITUNE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "OMNITUNE_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  set(OMNITUNE_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

if(OMNITUNE_SANITIZE)
  add_compile_options(-fsanitize=${OMNITUNE_SANITIZERS} -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=${OMNITUNE_SANITIZERS})
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_subdirectory(control)
add_subdirectory(trajectory)

if(NOT OMNITUNE_CONTROL_ONLY)
  find_package(Threads REQUIRED)
  find_package(Ceres REQUIRED)
  find_package(NLopt REQUIRED)
  find_package(fmt REQUIRED)
  find_package(yaml-cpp REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  find_package(muparser REQUIRED)
  find_package(CLI11 REQUIRED)
  include(OmnituneBullet)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)  # plots (cairo driver: pngcairo, svg)
  pkg_check_modules(RE2 REQUIRED IMPORTED_TARGET re2)  # from_filename patterns: linear-time matching
  find_package(BZip2 REQUIRED)  # bz2-compressed bag chunks (rosbag record --bz2)
  pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)  # lz4-compressed bag chunks (rosbag record --lz4)

  add_subdirectory(common)
  add_subdirectory(ident)
  add_subdirectory(tuning)
  add_subdirectory(plant)
  add_subdirectory(evaluation)
  add_subdirectory(workflow)
  add_subdirectory(apps)
  if(OMNITUNE_FUZZ)
    add_subdirectory(tests/fuzz)
  endif()

  if(OMNITUNE_BUILD_TESTS)
    find_package(GTest REQUIRED)
    enable_testing()
    add_subdirectory(tests)
  endif()
endif()

# Installed package: a robot runtime does find_package(omnitune) and links omnitune::control.
include(CMakePackageConfigHelpers)
install(EXPORT omnituneTargets NAMESPACE omnitune:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/omnitune)
configure_package_config_file(cmake/omnituneConfig.cmake.in
  "${CMAKE_CURRENT_BINARY_DIR}/omnituneConfig.cmake"
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/omnitune)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/omnituneConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/omnituneConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/omnituneConfigVersion.cmake"
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/omnitune)

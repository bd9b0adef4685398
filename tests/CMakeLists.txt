# One gtest executable per module (tests/<module>/*.cc), plus the command-line tests.
include(GoogleTest)

add_library(omnitune_testing INTERFACE)
target_include_directories(omnitune_testing INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(omnitune_testing INTERFACE
  OMNITUNE_BIN="$<TARGET_FILE:omnitune>"
  OMNITUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  OMNITUNE_EIGEN_INCLUDE="$<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>")
target_link_libraries(omnitune_testing INTERFACE GTest::gtest GTest::gmock GTest::gtest_main)

# The test code is built for a short build, not for speed: it mostly drives the libraries (built
# with the project's optimisation) and the command line. -O1 and unity batches of a few files,
# which parse the heavy headers (Eigen, nlohmann, gtest) once per batch instead of once per file,
# cut the first build by minutes (docs/building.md). OMNITUNE_FAST_TEST_BUILD=OFF builds the tests
# like the rest.
option(OMNITUNE_FAST_TEST_BUILD "Build the tests at -O1 in unity batches (a shorter first build)" ON)
function(omnitune_test_build_speed target)
  if(OMNITUNE_FAST_TEST_BUILD AND NOT OMNITUNE_SANITIZE)
    target_compile_options(${target} PRIVATE $<$<CONFIG:Release>:-O1>)
  endif()
  # File-local names must be unique within a test folder (a batch is one unit); the command-line
  # tests share their helpers through testing/cli_expect.h.
  if(OMNITUNE_FAST_TEST_BUILD)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
    # A file that replaces the global operator new and delete is built alone (inside a batch, the
    # compiler would see the replacements next to the other files' allocations) and without
    # GCC's new/delete pairing check, which at -O1 takes the replacements' own malloc/free pairs
    # for mismatches.
    get_target_property(sources ${target} SOURCES)
    foreach(source IN LISTS sources)
      file(READ "${source}" text)
      if(text MATCHES "operator new")
        set_source_files_properties("${source}" TARGET_DIRECTORY ${target} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON
                                  COMPILE_OPTIONS $<$<CXX_COMPILER_ID:GNU>:-Wno-mismatched-new-delete>)
      endif()
    endforeach()
  endif()
endfunction()

function(omnitune_module_tests module)
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cc")
  if(NOT sources)
    return()
  endif()
  add_executable(omnitune_${module}_tests ${sources})
  target_link_libraries(omnitune_${module}_tests PRIVATE omnitune_testing ${ARGN})
  omnitune_set_warnings(omnitune_${module}_tests)
  omnitune_test_build_speed(omnitune_${module}_tests)
  add_dependencies(omnitune_${module}_tests omnitune)
  # NO_PRETTY_VALUES: test names end with the name generator's name (or the index), never with a
  # dump of the parameter's bytes.
  gtest_discover_tests(omnitune_${module}_tests DISCOVERY_TIMEOUT 60 NO_PRETTY_VALUES
    PROPERTIES ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
endfunction()

omnitune_module_tests(control omnitune::control)
omnitune_module_tests(common omnitune::common)
omnitune_module_tests(ident omnitune::ident yaml-cpp nlohmann_json::nlohmann_json)
omnitune_module_tests(tuning omnitune::tuning omnitune::evaluation omnitune::ident yaml-cpp nlohmann_json::nlohmann_json)
omnitune_module_tests(plant omnitune::plant omnitune::ident yaml-cpp)
omnitune_module_tests(apps omnitune_app nlohmann_json::nlohmann_json yaml-cpp)
omnitune_module_tests(workflow omnitune::workflow nlohmann_json::nlohmann_json)
# The firmware export compiled for an ATmega2560 and a Cortex-M4F and run in simavr and QEMU.
omnitune_module_tests(firmware omnitune::tuning omnitune::control)

# An outside project that finds the installed package and links omnitune::control alone.
add_test(NAME consumer_find_package
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer -DSANITIZE=${OMNITUNE_SANITIZE}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)

# ROS 1 on a real roscore (started and stopped by the test, 127.0.0.1 only): built when the ROS 1
# node is; otherwise a placeholder that CTest reports as skipped, saying why.
if(OMNITUNE_HAVE_ROS1)
  add_executable(omnitune_ros1_tests ros1/ros1_test.cc)
  target_link_libraries(omnitune_ros1_tests PRIVATE omnitune_testing omnitune::tuning omnitune::evaluation omnitune::plant omnitune::control
                        omnitune::ident omnitune_ros1 nlohmann_json::nlohmann_json)
  target_compile_definitions(omnitune_ros1_tests PRIVATE OMNITUNE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  omnitune_set_warnings(omnitune_ros1_tests)
  add_dependencies(omnitune_ros1_tests omnitune omnitune_ros1_node omnitune_ros1_sim)
  # One process per test: the suite shares one roscore; RUN_SERIAL keeps its timing away from
  # the parallel Bullet tests. Every wait inside is bounded; 300 s is the outer bound. The
  # identification experiments on the simulated robot (issue 39) are their own test,
  # ros1_experiment (ctest -R experiment).
  add_test(NAME ros1 COMMAND omnitune_ros1_tests --gtest_filter=-Ros1.Experiment*)
  add_test(NAME ros1_experiment COMMAND omnitune_ros1_tests --gtest_filter=Ros1.Experiment*)
  set_tests_properties(ros1 ros1_experiment PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE
                       ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
else()
  add_test(NAME ros1 COMMAND ${CMAKE_COMMAND} -E echo
           "SKIPPED: ROS 1 not found at configure time (install libroscpp-dev ros-core libnav-msgs-dev libgeometry-msgs-dev libstd-msgs-dev libstd-srvs-dev libdiagnostic-msgs-dev: scripts/setup)")
  set_tests_properties(ros1 PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:")
endif()

# Monte-Carlo validation on a real one-node Slurm cluster (munged, slurmctld and slurmd started
# by the test on 127.0.0.1 with a generated configuration and free ports, stopped by it), merged
# and compared byte for byte with the local run. Prints "SKIPPED: why" when the daemons are
# missing or do not start. Every wait inside is bounded; 300 s is the outer bound.
add_test(NAME slurm_one_node
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/one_node_test.sh $<TARGET_FILE:omnitune> ${CMAKE_CURRENT_SOURCE_DIR}/slurm/data)
set_tests_properties(slurm_one_node PROPERTIES TIMEOUT 300 SKIP_REGULAR_EXPRESSION "SKIPPED:")

# A short smoke of the mutation pass over the command line (scripts/cli-mutate; the long runs are
# by hand): 40 fixed cases, any crash, exit 3, hang, unbounded message or stray file fails it.
find_program(OMNITUNE_PYTHON3 python3)
if(OMNITUNE_PYTHON3)
  add_test(NAME cli_mutate_smoke
    COMMAND ${OMNITUNE_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/cli-mutate --bin $<TARGET_FILE:omnitune>
      --cases 40 --seed 1 --timeout 60)
  set_tests_properties(cli_mutate_smoke PROPERTIES TIMEOUT 300)
endif()

# omnitune::tuning: controller design: IMC PI wheel loops, Bessel-pole PD pose loops, the
# feed-forward window, discrete-time margins, the controller document and the exports.
file(GLOB OMNITUNE_TUNING_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc")
add_library(omnitune_tuning STATIC ${OMNITUNE_TUNING_SOURCES})
add_library(omnitune::tuning ALIAS omnitune_tuning)
target_include_directories(omnitune_tuning PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                       PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
omnitune_set_warnings(omnitune_tuning)
omnitune_unity_build(omnitune_tuning)
target_link_libraries(omnitune_tuning
  PUBLIC omnitune::control omnitune::trajectory omnitune::common omnitune::ident omnitune::plant
  PRIVATE yaml-cpp nlohmann_json::nlohmann_json fmt::fmt Eigen3::Eigen)

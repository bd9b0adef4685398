// libFuzzer target: a robot description (omnitune-robot/1 YAML); what loads must write back to
// a description that loads again.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "fuzz_util.h"
#include "omnitune/plant/robot.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  omnitune::fuzz::Guarded([&] {
    const auto robot = omnitune::plant::ParseRobot(omnitune::fuzz::Text(data, size), "robot.yaml");
    const std::string again = omnitune::plant::WriteRobotYaml(robot);
    try {
      (void)omnitune::plant::ParseRobot(again, "robot_again.yaml");
    } catch (const std::invalid_argument&) {
      std::abort();  // the writer produced a description its own reader refuses
    }
  });
  return 0;
}

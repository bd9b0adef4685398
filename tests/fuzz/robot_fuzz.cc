// libFuzzer target: a robot description (omnitune-robot/1 YAML); what loads must write back to
// a description that loads again.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "fuzz_util.h"
#include "omnitune/plant/robot.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = omnitune::fuzz::Scratch("robot.yaml", {reinterpret_cast<const char*>(data), size});
  omnitune::fuzz::Guarded([&] {
    const auto robot = omnitune::plant::LoadRobot(path);
    const std::string again = omnitune::fuzz::Scratch("robot_again.yaml", omnitune::plant::WriteRobotYaml(robot));
    try {
      (void)omnitune::plant::LoadRobot(again);
    } catch (const std::invalid_argument&) {
      std::abort();  // the writer produced a description its own reader refuses
    }
  });
  return 0;
}

// MakeBulletPlant through the physics module (libomnitune_physics.so, plant/src/bullet_plant.cc):
// Bullet is mapped only by programs that simulate with it (omnitune/common/module.h).
#include <cstdint>
#include <memory>

#include "omnitune/common/module.h"
#include "omnitune/plant/plant.h"

namespace omnitune::plant {

std::unique_ptr<Plant> MakeBulletPlant(const RobotDescription& robot, std::uint64_t seed) {
  using Factory = Plant* (*)(const RobotDescription*, std::uint64_t);
  // Looked up once (a thread-safe static); the module stays loaded for the process's life.
  static const auto make =
      reinterpret_cast<Factory>(common::ModuleSymbol("omnitune_physics", "omnitune_make_bullet_plant"));
  return std::unique_ptr<Plant>(make(&robot, seed));
}

}  // namespace omnitune::plant

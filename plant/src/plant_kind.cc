#include "omnitune/plant/plant.h"

namespace omnitune::plant {

const char* ToString(PlantKind kind) noexcept {
  switch (kind) {
    case PlantKind::kBullet:
      return "bullet";
    case PlantKind::kIdeal:
      return "ideal";
  }
  return "?";
}

std::optional<PlantKind> ParsePlantKind(std::string_view name) noexcept {
  for (const PlantKind kind : {PlantKind::kBullet, PlantKind::kIdeal}) {
    if (name == ToString(kind)) return kind;
  }
  return std::nullopt;
}

std::unique_ptr<Plant> MakePlant(PlantKind kind, const RobotDescription& robot, std::uint64_t seed) {
  return kind == PlantKind::kBullet ? MakeBulletPlant(robot, seed) : MakeIdealPlant(robot, seed);
}

}  // namespace omnitune::plant

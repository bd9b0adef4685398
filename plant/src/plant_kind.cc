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

namespace {

constexpr PlantKind kPlantKinds[] = {PlantKind::kBullet, PlantKind::kIdeal};

}  // namespace

std::vector<std::string> PlantKindNames() {
  std::vector<std::string> names;
  for (const PlantKind kind : kPlantKinds) names.emplace_back(ToString(kind));
  return names;
}

std::optional<PlantKind> ParsePlantKind(std::string_view name) noexcept {
  for (const PlantKind kind : kPlantKinds) {
    if (name == ToString(kind)) return kind;
  }
  return std::nullopt;
}

std::unique_ptr<Plant> MakePlant(PlantKind kind, const RobotDescription& robot, std::uint64_t seed) {
  return kind == PlantKind::kBullet ? MakeBulletPlant(robot, seed) : MakeIdealPlant(robot, seed);
}

}  // namespace omnitune::plant

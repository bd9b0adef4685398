// Skeleton translation unit of omnitune::plant; replaced as the module's capability lands.
namespace omnitune::plant {
const char* ModuleName() noexcept { return "plant"; }
}  // namespace omnitune::plant

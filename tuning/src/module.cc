// Skeleton translation unit of omnitune::tuning; replaced as the module's capability lands.
namespace omnitune::tuning {
const char* ModuleName() noexcept { return "tuning"; }
}  // namespace omnitune::tuning

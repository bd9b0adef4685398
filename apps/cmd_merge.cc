// omnitune merge SHARDS... -o DOC: the shard documents of a split job joined (workflow/shards.h).
#include <memory>
#include <string>
#include <vector>

#include "common.h"
#include "omnitune/workflow/shards.h"

namespace omnitune::app {

void RegisterMerge(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("merge", "Merge the shard documents of a split job (validate --samples, fleet)");
  struct Opts {
    std::vector<std::string> shards;
    std::string output;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("SHARDS", o->shards, "Shard documents (JSON), in any order")->required();
  sub->add_option("-o,--output", o->output, "The merged document");
  reg.Add(sub, [o, &reg]() -> int { return RunMerge(o->shards, o->output, reg.global); });
}

}  // namespace omnitune::app

// omnitune export --controller controller.yaml --format ros2|ros1|header|json [-o FILE]
#include "common.h"

namespace omnitune::app {

void RegisterExport(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("export", "Write the robot runtime's configuration from a controller configuration");
  struct Opts {
    std::string controller, format, output;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("--controller", o->controller, "Controller configuration (omnitune-controller/1 YAML)")->required();
  sub->add_option("--format", o->format, "Output format")->required()->check(CLI::IsMember({"ros2", "ros1", "header", "json"}));
  sub->add_option("-o,--output", o->output, "Output file (stdout if omitted)");
  (void)reg;
  reg.Add(sub, [o]() -> int {
    RequireFile(o->controller, "--controller");
    throw NotBuiltError("export needs the controller configuration reader (issue 5)");
  });
}

}  // namespace omnitune::app

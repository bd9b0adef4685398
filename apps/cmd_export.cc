// omnitune export --controller controller.yaml --format ros2|ros1|header|json [-o FILE] [--force]
#include <iostream>
#include <memory>

#include "common.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/tuning/export.h"
#include "omnitune/workflow/steps.h"

namespace omnitune::app {

void RegisterExport(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("export", "Write the robot runtime's configuration from a controller configuration");
  struct Opts {
    std::string controller, format, output, node = "omni_controller", ns, prefix = "omnitune";
    bool force = false, fixed_point = false;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("--controller", o->controller, "Controller configuration (omnitune-controller/1 YAML)")->required();
  std::string help = "Output format:";
  std::vector<std::string> names;
  for (const tuning::ExportFormat& f : tuning::ExportFormats()) {
    help += std::string(names.empty() ? " " : ", ") + f.name + " (" + f.description + ")";
    names.push_back(f.name);
  }
  sub->add_option("--format", o->format, help)->required()->check(CLI::IsMember(names));
  sub->add_option("-o,--output", o->output, "Output file (stdout if omitted)");
  sub->add_option("--node", o->node, "ROS 2 node name: name, /ns/name or /**")->capture_default_str();
  auto* ns = sub->add_option("--namespace", o->ns, "ROS 1 parameter namespace (default: the --node name; \"\" for none)");
  sub->add_option("--prefix", o->prefix, "Identifier prefix of the header's constants")->capture_default_str();
  sub->add_flag("--force", o->force, "Write the file even when the recomputed margins fail (exit code 0, warnings)");
  sub->add_flag("--fixed-point", o->fixed_point,
                "With --format firmware: Q16.16 fixed point instead of 32-bit float (bounds checked and stated)");
  reg.Add(sub, [o, ns, &reg]() -> int {
    RequireFile(o->controller, "--controller");
    RefuseOutputOverInput(o->output, {{"--controller", o->controller}});
    const tuning::ControllerConfig c = tuning::ReadControllerConfig(o->controller, /*allow_wheel_only=*/true);
    ExportStepOptions e;
    e.format = o->format;
    e.node = o->node;
    if (ns->count() > 0) e.ros1_namespace = o->ns;
    e.prefix = o->prefix;
    e.force = o->force;
    e.fixed_point = o->fixed_point;
    e.source = o->controller;
    const tuning::ExportFormat* format = tuning::FindExportFormat(o->format);
    if (format != nullptr && format->write_files != nullptr && o->output.empty()) {
      throw std::invalid_argument("--format " + o->format + ": writes a folder of files, expected -o DIR");
    }
    const ExportStepResult r = RunExportStep(c, e, reg.global);
    if (!r.written) return kExitRejected;
    if (!r.files.empty()) {
      WriteTree(o->output, r.files);
      Note(reg.global, "wrote " + std::to_string(r.files.size()) + " files to " + o->output + " (" + o->format + ")");
    } else if (o->output.empty()) {
      std::cout << r.text;
    } else {
      WriteFileAtomic(o->output, r.text);
      Note(reg.global, "wrote " + o->output + " (" + o->format + ")");
    }
    return kExitOk;
  });
}

}  // namespace omnitune::app

#include "omnitune/tuning/export.h"
#include "omnitune/tuning/firmware.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "omnitune/tuning/margins.h"

namespace omnitune::tuning {

namespace {


void Judge(const std::string& what, const LoopMargins& m, double max_ms, const MarginFigures* stored, ExportCheck* out) {
  out->notes.push_back(fmt::format("margins (recomputed by export) {}: stable {}, GM {:.4g}, PM {:.4g} deg, Ms {:.4g}",
                                   what, m.stable ? "yes" : "NO", m.gain_margin, m.phase_margin_deg, m.peak_sensitivity));
  if (!m.stable) {
    out->accepted = false;
    out->failures.push_back(fmt::format("{} is unstable (largest closed-loop pole |z| = {:.4f})", what, m.spectral_radius));
  } else if (m.peak_sensitivity > max_ms) {
    out->accepted = false;
    out->failures.push_back(fmt::format("{}: peak sensitivity Ms = {:.3f} exceeds max_ms = {:.3g}", what,
                                        m.peak_sensitivity, max_ms));
  }
  if (stored == nullptr) return;
  if (stored->stable != m.stable || std::abs(stored->Ms - m.peak_sensitivity) > 1e-6 * std::max(1.0, m.peak_sensitivity)) {
    out->warnings.push_back(fmt::format("{}: the margins block says Ms = {:.6g} ({}), the gains give Ms = {:.6g} ({}); "
                                        "the block is stale (edited gains?) and was ignored",
                                        what, stored->Ms, stored->stable ? "stable" : "unstable", m.peak_sensitivity,
                                        m.stable ? "stable" : "unstable"));
  } else if (!stored->stable_over_spread) {
    // Only tune knows the fitted spread; its verdict holds while the gains are unchanged. It is a
    // warning: `tune --nominal-only` accepts such a configuration on purpose.
    out->warnings.push_back(what + ": unstable at a corner of the fitted spread (margins block written by tune)");
  }
}

using Writer = std::string (*)(const control::RuntimeConfig&, const control::WriteOptions&);

std::string Write(const ControllerConfig& c, const control::WriteOptions& o, Writer writer) {
  ValidateControllerConfig(c);
  return writer(RuntimeConfigFrom(c), o);
}

control::WriteOptions Named(const std::string& node, const std::string& ns, const std::string& prefix) {
  control::WriteOptions o;
  o.ros2_node = node;
  o.ros1_namespace = ns;
  o.header_prefix = prefix;
  return o;
}

}  // namespace

ExportCheck CheckForExport(const ControllerConfig& c) {
  ValidateControllerConfig(c);
  ExportCheck out;
  const double max_ms = c.margins ? c.margins->max_ms : 2.0;
  const auto model = [](const std::string& key, double K, double tau, double L) {
    if (!(K > 0.0) || !(tau > 0.0) || !(L >= 0.0)) {
      throw std::invalid_argument(fmt::format("{}: found K = {}, tau = {}, L = {}, expected K > 0, tau > 0, L >= 0 to "
                                              "recompute the margins",
                                              key, K, tau, L));
    }
    return FirstOrderModel{K, tau, L};
  };
  const auto& pi = c.wheel_pi;
  const LoopMargins wheel =
      ComputeMargins(WheelPiLoop(model("wheel_pi", pi.K, pi.tau, pi.L), pi.Kc, pi.Ti, pi.period));
  Judge("wheel PI loop", wheel, max_ms, c.margins ? &c.margins->wheel_pi : nullptr, &out);
  for (std::size_t i = 0; i < c.motor_pi.size(); ++i) {
    const MotorPi& m = c.motor_pi[i];
    const LoopMargins mm = ComputeMargins(
        WheelPiLoop(model(fmt::format("motor_pi[{}]", i), m.K, m.tau, m.L), m.Kc, m.Ti, pi.period));
    Judge("wheel PI loop of " + m.name, mm, max_ms, nullptr, &out);
  }
  for (std::size_t a = 0; a < 3 && c.has_pose; ++a) {
    const PoseAxisConfig& x = c.pose.axes[a];
    const std::string key = std::string("pose.") + control::kAxisNames[a];
    const LoopMargins m = ComputeMargins(PosePdLoop(model(key, x.K, x.tau, x.L), x.Kc, x.Td, c.pose.period));
    Judge(std::string("pose loop ") + control::kAxisNames[a], m, max_ms, c.margins ? &c.margins->pose[a] : nullptr, &out);
  }
  return out;
}

std::string ExportRos2(const ControllerConfig& c, const control::WriteOptions& o) {
  return Write(c, o, control::WriteRuntimeRos2);
}

std::string ExportRos1(const ControllerConfig& c, const control::WriteOptions& o) {
  return Write(c, o, control::WriteRuntimeRos1);
}

std::string ExportHeader(const ControllerConfig& c, const control::WriteOptions& o) {
  return Write(c, o, control::WriteRuntimeHeader);
}

std::string ExportJson(const ControllerConfig& c, const control::WriteOptions& o) {
  return Write(c, o, control::WriteRuntimeJson);
}

const std::vector<ExportFormat>& ExportFormats() {
  static const std::vector<ExportFormat> formats = {
      {"ros2", "ROS 2 parameter file", "omni_controller.ros2.yaml",
       [](const ControllerConfig& c, const control::WriteOptions& o) { return ExportRos2(c, o); }},
      {"ros1", "ROS 1 rosparam YAML", "omni_controller.ros1.yaml",
       [](const ControllerConfig& c, const control::WriteOptions& o) { return ExportRos1(c, o); }},
      {"header", "C/C++ header", "omni_controller.h",
       [](const ControllerConfig& c, const control::WriteOptions& o) { return ExportHeader(c, o); }},
      {"json", "JSON", "omni_controller.json",
       [](const ControllerConfig& c, const control::WriteOptions& o) { return ExportJson(c, o); }},
      {"firmware", "C99 sources of the wheel loops for a microcontroller (a folder; float, or Q16.16 with --fixed-point)",
       "firmware", nullptr, &ExportFirmware, true},
  };
  return formats;
}

const ExportFormat* FindExportFormat(const std::string& name) {
  for (const ExportFormat& f : ExportFormats()) {
    if (name == f.name) return &f;
  }
  return nullptr;
}

std::string ExportFormatChoices() {
  const auto& formats = ExportFormats();
  std::string out;
  for (std::size_t i = 0; i < formats.size(); ++i) {
    out += (i == 0 ? "" : i + 1 == formats.size() ? " or " : ", ") + std::string(formats[i].name);
  }
  return out;
}

std::string ExportRos2(const ControllerConfig& c, const std::string& node) {
  return ExportRos2(c, Named(node, "omni_controller", "omnitune"));
}

std::string ExportRos1(const ControllerConfig& c, const std::string& ns) {
  return ExportRos1(c, Named("omni_controller", ns, "omnitune"));
}

std::string ExportHeader(const ControllerConfig& c, const std::string& prefix) {
  return ExportHeader(c, Named("omni_controller", "omni_controller", prefix));
}

}  // namespace omnitune::tuning

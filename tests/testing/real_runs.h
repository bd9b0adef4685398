#pragma once
// Manifests over the authors' real square runs (trajectories/real-logs/sq_<speed>_<M>.csv),
// written at test time into a scratch folder: the logs are read where they are, never copied.

#include <filesystem>
#include <functional>
#include <regex>
#include <string>
#include <vector>

#include "testing/test_util.h"

namespace omnitune::testing {

struct RealSquareRun {
  std::string path;
  double speed = 0.0;
  int M = 0;
};

/// Every sq_<speed>_<M>.csv under `real`/trajectories/real-logs, sorted by speed then M.
inline std::vector<RealSquareRun> RealSquareRuns(const fs::path& real) {
  std::vector<RealSquareRun> runs;
  const std::regex name(R"(sq_([0-9.]+)_([0-9]+)\.csv)");
  for (const auto& e : fs::directory_iterator(real / "trajectories" / "real-logs")) {
    std::smatch m;
    const std::string file = e.path().filename().string();
    if (std::regex_match(file, m, name)) runs.push_back({e.path().string(), std::stod(m[1]), std::stoi(m[2])});
  }
  std::sort(runs.begin(), runs.end(), [](const RealSquareRun& a, const RealSquareRun& b) {
    return a.speed != b.speed ? a.speed < b.speed : a.M < b.M;
  });
  return runs;
}

/// A manifest of the runs that `keep` selects, in the authors' logger format.
inline std::string RealRunsManifest(const std::vector<RealSquareRun>& runs,
                                    const std::function<bool(const RealSquareRun&)>& keep) {
  std::string y = "format: omnitune-dataset/1\nname: 5dpo real squares\nread: {preset: 5dpo-trajectory-log}\nexperiments:\n";
  for (const auto& r : runs) {
    if (!keep(r)) continue;
    y += "  - {kind: trajectory_run, file: '" + r.path + "', trajectory: square, speed: " + std::to_string(r.speed) +
         ", window: " + std::to_string(r.M) +
         ", pose: [px, py, pth], reference: [px_r, py_r, pth_r], command: [v_r_rob, vn_r_rob, w_r_rob], velocity: "
         "[v_rob, vn_rob, w_rob]}\n";
  }
  return y;
}

/// The authors' controller of the real runs (their logs' metadata: fitted body K, their PD
/// gains, paper feed-forward; wheel PI of the paper, firmware dead-zone compensation).
inline constexpr const char* kAuthorsRealController = R"(format: omnitune-controller/1
robot: {kinematics: omni3, wheel_distance: 0.191367, wheel_diameter: 0.098566, wheel_signs: [-1, -1, -1]}
wheel_pi:   {K: 2.737442, tau: 0.208736, L: 0.0, tau_cl: 0.139157, Kc: 0.547957, Ti: 0.208736, period: 0.01, v_max: 24.0}
dead_zone:  {V0: 1.5, Vd: 1.0}
pose:
  period: 0.04
  settling_time: 0.7
  v:  {K: 1.01965, tau: 0.121203, Kc: 5.31322, Td: 0.0744845}
  vn: {K: 1.03142, tau: 0.105652, Kc: 4.57866, Td: 0.0473159}
  w:  {K: 0.978735, tau: 0.0908265, Kc: 4.14804, Td: 0.0127519}
feedforward: {mode: paper, time_window: 0.40, point_spacing: 0.04}
)";

}  // namespace omnitune::testing

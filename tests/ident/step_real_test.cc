// The step identification on the authors' real logs (read at run time, never copied): the
// wheel-motor steps against the authors' own fits (author_step_fits.csv, behind the paper's
// Table 1), the paper's wheel model, and the body-velocity steps (behind Table 3).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "omnitune/ident/deadzone.h"
#include "omnitune/ident/models.h"
#include "testing/test_util.h"

namespace omnitune::ident {

using common::Median;
using common::Summarise;
using common::SummaryStatistics;
namespace {

using omnitune::testing::TempDir;
using omnitune::testing::WriteFile;

// The authors' tables mix text and numbers, which ReadCsv (numeric logs) rejects by design:
// a plain split is enough for these two small files.
std::vector<std::map<std::string, std::string>> ReadTable(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
  const auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::string cell;
    bool quoted = false;
    for (char c : s) {
      if (c == '"') {
        quoted = !quoted;
      } else if (c == ',' && !quoted) {
        out.push_back(cell);
        cell.clear();
      } else if (c != '\r') {
        cell += c;
      }
    }
    out.push_back(cell);
    return out;
  };
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (header.empty()) {
      header = split(line);
      continue;
    }
    const auto cells = split(line);
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(row);
  }
  return rows;
}

double Median(std::vector<double> v) { return Summarise(std::move(v)).median; }

struct Loaded {
  Dataset dataset;
  std::vector<TimeSeries> logs;
};

Loaded Load(const std::string& manifest) {
  Loaded l;
  l.dataset = LoadManifest(manifest);
  for (const auto& x : l.dataset.experiments) l.logs.push_back(LoadExperiment(l.dataset, x));
  return l;
}

std::string MotorManifest(const std::filesystem::path& dir) {
  const std::string m = (dir / "motors-step").string();
  return "format: omnitune-dataset/1\n"
         "name: 5dpo-motors\n"
         "robot: {kinematics: omni3, wheel_distance: 0.191367, wheel_diameter: 0.098566, wheel_signs: [-1, -1, -1]}\n"
         "channels:\n"
         "  V1: pwm1 * vbatt / 1023\n  V2: pwm2 * vbatt / 1023\n  V3: pwm3 * vbatt / 1023\n"
         "  w1: o1 * 2 * _pi / 12288 / 0.01\n  w2: o2 * 2 * _pi / 12288 / 0.01\n  w3: o3 * 2 * _pi / 12288 / 0.01\n"
         "  dw1: w1 - wWh1\n  dw2: w2 - wWh2\n  dw3: w3 - wWh3\n"
         "experiments:\n"
         "  - {kind: wheel_step, motion: w, file: \"" + m + "/run-1_pwm_w(1)_raw.csv\", input: [V1, V2, V3], output: [w1, w2, w3]}\n"
         "  - {kind: wheel_step, motion: v, file: \"" + m + "/run-2_pwm_v(1)_raw.csv\", input: [V1, V2, V3], output: [w1, w2, w3]}\n"
         "  - {kind: wheel_step, motion: vn, file: \"" + m + "/run-2_pwm_vn(1)_raw.csv\", input: [V1, V2, V3], output: [w1, w2, w3]}\n";
}

const SegmentReport* FindSegment(const IdentReport& r, const std::string& file_end, const std::string& output,
                                 double t_step) {
  for (const auto& s : r.segments) {
    if (s.file.size() >= file_end.size() && s.file.compare(s.file.size() - file_end.size(), file_end.size(), file_end) == 0 &&
        s.output == output && std::abs(s.segment.t_step - t_step) < 0.006) {
      return &s;
    }
  }
  return nullptr;
}

TEST(StepReal, WheelMotorStepsMatchTheAuthorsFits) {
  OMNITUNE_REQUIRE_REAL_DATA(dir);
  const TempDir tmp;
  WriteFile(tmp / "motors.yaml", MotorManifest(dir));
  const Loaded data = Load(tmp / "motors.yaml");
  // The wheel speed from raw ticks agrees with the logged wWh columns (rad/s, wheel side).
  for (const auto& log : data.logs) {
    for (const char* c : {"dw1", "dw2", "dw3"}) {
      for (double d : log.Channel(c)) ASSERT_LT(std::abs(d), 1e-6) << log.source() << " " << c;
    }
  }
  IdentOptions o;
  o.fit.fit_dead_time = false;  // the authors' model
  const IdentReport r = Identify(data.dataset, data.logs, o);

  const auto authors = ReadTable(dir / "motors-step" / "author_step_fits.csv");
  ASSERT_EQ(authors.size(), 15u);
  // Each valid segment is one the authors fitted, and each of theirs is found and valid.
  EXPECT_EQ(r.valid_count(), authors.size());
  double worst_K = 0.0;
  double worst_tau = 0.0;
  int within_3 = 0;
  std::map<std::string, std::vector<double>> ours_K, ours_tau, their_K, their_tau;
  for (const auto& a : authors) {
    const std::string output = "w" + a.at("motor_sheet").substr(a.at("motor_sheet").size() - 1);
    // The xlsx row of the step start is the CSV line (header on line 1, t = 0 on line 2).
    const double t_step = (std::stod(a.at("xlsx_row_step_start")) - 2.0) * 0.01;
    const SegmentReport* s = FindSegment(r, a.at("raw_csv"), output, t_step);
    ASSERT_NE(s, nullptr) << a.at("raw_csv") << " " << output << " t = " << t_step;
    EXPECT_TRUE(s->valid) << s->reason;
    const double K = std::stod(a.at("K_wheel=K/12"));
    const double tau = std::stod(a.at("tau_fitted_s"));
    const double dK = s->fit.model.K / K - 1.0;
    const double dtau = s->fit.model.tau / tau - 1.0;
    worst_K = std::max(worst_K, std::abs(dK));
    worst_tau = std::max(worst_tau, std::abs(dtau));
    if (std::abs(dK) <= 0.03) ++within_3;
    // tau within 10 % of theirs for every step.
    EXPECT_NEAR(dtau, 0.0, 0.10) << a.at("raw_csv") << " " << output << " t = " << t_step;
    // K within 3 %, except where the level before the step was still rising (the vn steps at
    // 36.88 s, 2.4 s after starting from standstill): the authors' initial level is the mean
    // of an earlier window, ours the level at the step, which shifts K by 4-5 %.
    EXPECT_NEAR(dK, 0.0, std::abs(t_step - 36.88) < 0.01 ? 0.05 : 0.03)
        << a.at("raw_csv") << " " << output << " t = " << t_step;
    const std::string motion = control::AxisName(s->motion);
    ours_K[motion].push_back(s->fit.model.K);
    ours_tau[motion].push_back(s->fit.model.tau);
    their_K[motion].push_back(K);
    their_tau[motion].push_back(tau);
  }
  EXPECT_GE(within_3, 13);
  std::printf("wheel steps: worst K deviation %.1f %%, worst tau deviation %.1f %%, %d of 15 K within 3 %%\n",
              100 * worst_K, 100 * worst_tau, within_3);
  for (const auto& [motion, v] : ours_K) {
    const double dK = Median(v) / Median(their_K[motion]) - 1.0;
    const double dtau = Median(ours_tau[motion]) / Median(their_tau[motion]) - 1.0;
    std::printf("wheel %-2s median K %.4f (theirs %.4f, %+.1f %%), tau %.4f (theirs %.4f, %+.1f %%)\n", motion.c_str(),
                Median(v), Median(their_K[motion]), 100 * dK, Median(ours_tau[motion]), Median(their_tau[motion]),
                100 * dtau);
    EXPECT_NEAR(dK, 0.0, 0.03) << motion;
    EXPECT_NEAR(dtau, 0.0, 0.10) << motion;
  }
  // The paper's wheel model (mean over motions of the per-motion means, Table 1) came from
  // seven logs; these three reproduce it within 2 % (K) and 5 % (tau).
  ASSERT_TRUE(r.wheel_model.has_value());
  std::printf("wheel model K = %.4f (paper 2.7374), tau = %.4f s (paper 0.2087)\n", r.wheel_model->K,
              r.wheel_model->tau);
  EXPECT_NEAR(r.wheel_model->K / 2.7374, 1.0, 0.02);
  EXPECT_NEAR(r.wheel_model->tau / 0.2087, 1.0, 0.05);
  EXPECT_EQ(r.wheel_model->L, 0.0);
  // Every other step found goes from or to zero.
  for (const auto& s : r.segments) {
    if (!s.valid) {
      EXPECT_TRUE(s.reason == "step from zero" || s.reason == "step to zero") << s.reason;
    }
  }
}

TEST(StepReal, WheelMotorDeadTimesWithLFree) {
  OMNITUNE_REQUIRE_REAL_DATA(dir);
  const TempDir tmp;
  WriteFile(tmp / "motors.yaml", MotorManifest(dir));
  const Loaded data = Load(tmp / "motors.yaml");
  const IdentReport r = Identify(data.dataset, data.logs);
  ASSERT_EQ(r.valid_count(), 15u);
  std::vector<double> L;
  for (const auto& s : r.segments) {
    if (s.valid) L.push_back(s.fit.model.L);
  }
  const auto st = Summarise(L);
  std::printf("wheel dead times (L free): n %zu, mean %.4f s, median %.4f s, min %.4f s, max %.4f s\n", st.n, st.mean,
              st.median, st.min, st.max);
  // A 100 Hz loop with speeds averaged over the last period: well under 0.1 s.
  EXPECT_GE(st.min, 0.0);
  EXPECT_LT(st.max, 0.1);
  EXPECT_NEAR(r.wheel_model->K / 2.7374, 1.0, 0.03);
}

TEST(StepReal, BodyVelocityStepsMatchTheAuthorsMedians) {
  OMNITUNE_REQUIRE_REAL_DATA(dir);
  const TempDir tmp;
  const std::string b = (dir / "body-step").string();
  WriteFile(tmp / "body.yaml",
            "format: omnitune-dataset/1\n"
            "robot: {kinematics: omni3, wheel_distance: 0.191367, wheel_diameter: 0.098566, wheel_signs: [-1, -1, -1]}\n"
            "read: {header: false, columns: [t, enc1, enc2, enc3, pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, vn_ref, w_ref, vbatt]}\n"
            "channels:\n"
            "  w1: enc1 * 2 * _pi / 12288 / 0.01\n  w2: enc2 * 2 * _pi / 12288 / 0.01\n  w3: enc3 * 2 * _pi / 12288 / 0.01\n"
            "body_velocity: [w1, w2, w3]\n"
            "experiments:\n"
            "  - {kind: body_step, motion: v, file: " + b + "/v_1.csv, input: v_ref, output: v}\n"
            "  - {kind: body_step, motion: vn, file: " + b + "/vn.csv, input: vn_ref, output: vn}\n"
            "  - {kind: body_step, motion: w, file: " + b + "/w_1.csv, input: w_ref, output: w}\n");
  const Loaded data = Load(tmp / "body.yaml");
  IdentOptions o;
  o.fit.fit_dead_time = false;
  const IdentReport r = Identify(data.dataset, data.logs, o);
  std::map<std::string, double> t0;  // the authors' times are relative to each log's start
  for (std::size_t e = 0; e < data.logs.size(); ++e) {
    const std::string f = data.dataset.experiments[e].file;
    t0[f.substr(f.find_last_of('/') + 1)] = data.logs[e].time().front();
  }
  const auto authors = ReadTable(dir / "body-step" / "author_step_fits.csv");
  ASSERT_EQ(authors.size(), 17u);
  std::map<std::string, std::vector<double>> ours_K, ours_tau, their_K, their_tau;
  for (const auto& a : authors) {
    const std::string log = a.at("source_log");
    const double t_step = std::stod(a.at("t_step_s")) + t0.at(log);
    const std::string motion = a.at("motion");
    const SegmentReport* s = FindSegment(r, log, motion, t_step);
    ASSERT_NE(s, nullptr) << log << " t = " << t_step;
    EXPECT_TRUE(s->valid) << log << " t = " << t_step << ": " << s->reason;
    EXPECT_EQ(s->fit.glitches, GlitchModel::kReject);  // excess reads, as the data README says
    ours_K[motion].push_back(s->fit.model.K);
    ours_tau[motion].push_back(s->fit.model.tau);
    their_K[motion].push_back(std::stod(a.at("Kp")));
    their_tau[motion].push_back(std::stod(a.at("tau_fitted_s")));
  }
  for (const auto& [motion, v] : ours_K) {
    const double dK = Median(v) / Median(their_K[motion]) - 1.0;
    const double dtau = Median(ours_tau[motion]) / Median(their_tau[motion]) - 1.0;
    std::printf("body %-2s median K %.4f (theirs %.4f, %+.1f %%), tau %.4f (theirs %.4f, %+.1f %%)\n", motion.c_str(),
                Median(v), Median(their_K[motion]), 100 * dK, Median(ours_tau[motion]), Median(their_tau[motion]),
                100 * dtau);
    EXPECT_NEAR(dK, 0.0, 0.03) << motion;
    EXPECT_NEAR(dtau, 0.0, 0.25) << motion;
  }
  ASSERT_EQ(r.body_model.size(), 3u);
  for (const auto& [motion, m] : r.body_model) {
    std::printf("body model %-2s (median of all valid steps): K %.4f, tau %.4f s\n", motion.c_str(), m.K, m.tau);
  }
}

// The steps from and to zero of the motor logs (54 of the 69 steps) give the dead zone of the
// moving motor; the rubber-floor staircases (the same robot) the breakaway from rest. Dry
// friction while turning is below the friction to break away, so the steps' dead zone lies
// below the staircases' in every motion.
TEST(StepReal, DeadZoneFromStepsBesideTheStaircases) {
  OMNITUNE_REQUIRE_REAL_DATA(dir);
  const TempDir tmp;
  WriteFile(tmp / "motors.yaml", MotorManifest(dir));
  const Loaded data = Load(tmp / "motors.yaml");
  const IdentReport r = Identify(data.dataset, data.logs);
  ASSERT_EQ(r.valid_count(), 15u);  // the zero steps do not enter K and tau
  const StepDeadZoneReport& dz = r.step_dead_zone;
  EXPECT_GE(dz.all.n, 40u);
  for (const auto& [motor, d] : dz.motors) {
    EXPECT_GE(d.n, 3u) << motor;
    EXPECT_TRUE(std::isfinite(d.mean_ci95[0])) << motor;
  }
  // The staircases: the median trial dead zone per motion (paper Table 2's statistic).
  std::string manifest =
      "format: omnitune-dataset/1\n"
      "read: {header: false, columns: [t, enc1, enc2, enc3, pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, vn_ref, "
      "w_ref, vbatt]}\n"
      "channels:\n"
      "  V1: pwm1 * vbatt / 1023\n  V2: pwm2 * vbatt / 1023\n  V3: pwm3 * vbatt / 1023\n"
      "  w1: enc1 * 2 * _pi / 12288 / 0.01\n  w2: enc2 * 2 * _pi / 12288 / 0.01\n  w3: enc3 * 2 * _pi / 12288 / 0.01\n"
      "experiments:\n";
  for (const char* m : {"v", "vn", "w"}) {
    for (int n = 1; n <= 10; ++n) {
      const bool v = std::string(m) == "v";  // v: wheels 1 and 2 only
      manifest += std::string("  - {kind: deadzone, motion: ") + m + ", file: \"" +
                  (dir / "deadzone-rubber" / ("deadzone_floor-rubber_" + std::string(m) + "_" + std::to_string(n) + ".txt"))
                      .string() +
                  (v ? "\", input: [V1, V2], output: [w1, w2]}\n" : "\", input: [V1, V2, V3], output: [w1, w2, w3]}\n");
    }
  }
  WriteFile(tmp / "stairs.yaml", manifest);
  const Loaded stairs = Load(tmp / "stairs.yaml");
  std::map<std::string, std::vector<double>> staircase;
  for (std::size_t e = 0; e < stairs.logs.size(); ++e) {
    const auto& x = stairs.dataset.experiments[e];
    const auto t = AnalyseDeadzone(stairs.logs[e], x.input, x.output);
    if (t.ok()) staircase[control::AxisName(x.motion)].push_back(t.dead_zone);
  }
  for (const char* m : {"v", "vn", "w"}) {
    ASSERT_EQ(dz.motions.count(m), 1u) << m;
    const DeadZoneSummary& d = dz.motions.at(m);
    const double stair = Median(staircase[m]);
    std::printf("dead zone %-2s: steps n %2zu mean %.3f V [%.3f, %.3f] median %.3f V; staircases (rubber) median %.3f V\n",
                m, d.n, d.mean, d.mean_ci95[0], d.mean_ci95[1], d.median, stair);
    EXPECT_GT(d.mean, 0.3) << m;
    EXPECT_LT(d.mean_ci95[1], stair) << m;
  }
  std::printf("dead zone all motors: n %zu mean %.3f V [%.3f, %.3f]; %zu zero steps did not move\n", dz.all.n,
              dz.all.mean, dz.all.mean_ci95[0], dz.all.mean_ci95[1], dz.inside);
}

}  // namespace
}  // namespace omnitune::ident

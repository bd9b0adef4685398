#include "omnitune/evaluation/score.h"
#include "short_number.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "omnitune/common/input_check.h"
#include "omnitune/trajectory/reference.h"

namespace omnitune::evaluation {

namespace {

constexpr double kPointPeriod = 0.04;  // reference points at the nominal 1 m/s [s]


}  // namespace

std::vector<control::Pose> ReadReferenceFile(const std::string& path) {
  common::RequireRegularFile(path, "reference trajectory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(path + ": cannot open the reference trajectory file");
  common::NoteInputFile(path);
  std::vector<control::Pose> poses;
  std::string line;
  for (std::size_t no = 1; std::getline(in, line); ++no) {
    for (char& c : line) {
      if (c == ',' || c == '\t' || c == ';' || c == '\r') c = ' ';
    }
    std::istringstream ls(line);
    std::string first;
    if (!(ls >> first) || first[0] == '#') continue;
    ls.clear();
    ls.seekg(0);
    double v[3];
    for (int k = 0; k < 3; ++k) {
      std::string cell;
      if (!(ls >> cell)) {
        throw std::invalid_argument(path + ":" + std::to_string(no) + ": " + std::to_string(k) +
                                    " values, expected x [m], y [m], theta [rad]");
      }
      std::size_t used = 0;
      try {
        v[k] = std::stod(cell, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != cell.size() || !std::isfinite(v[k])) {
        throw std::invalid_argument(path + ":" + std::to_string(no) + ": value " + std::to_string(k + 1) +
                                    " '" + cell + "' is not a finite number, expected x [m], y [m], theta [rad]");
      }
    }
    poses.push_back({v[0], v[1], v[2]});
  }
  if (poses.empty()) throw std::invalid_argument(path + ": no `x, y, theta` lines, expected a reference trajectory");
  return poses;
}

std::vector<control::Pose> RunTrajectory(const ident::TrajectoryRunSpec& spec) {
  if (!spec.reference_path.empty()) return ReadReferenceFile(spec.reference_path);
  return trajectory::GenerateReferenceTrajectory(trajectory::ParseReferenceShape(spec.trajectory));
}

RecordedRun ExtractRecordedRun(const ident::ExperimentSpec& x, const ident::TimeSeries& log, std::size_t drop_first) {
  if (x.kind != ident::ExperimentKind::kTrajectoryRun) {
    throw std::invalid_argument(x.where + ": experiment " + std::to_string(x.index) + " is of kind " +
                                ident::ToString(x.kind) + ", expected trajectory_run");
  }
  const std::string prefix = "experiments[" + std::to_string(x.index) + "]";
  RecordedRun run;
  run.experiment = x.index;
  run.file = x.file;
  run.path = x.path;
  run.where = x.where;
  run.trajectory = x.run.trajectory;
  run.speed = x.run.speed;
  run.window = x.run.window;
  run.period = log.MedianPeriod();
  try {
    run.trajectory_poses = RunTrajectory(x.run);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(x.where + ": " + prefix + ".trajectory: " + e.what());
  }

  auto channels = [&](const std::vector<std::string>& names) {
    std::array<const std::vector<double>*, 3> c{};
    for (std::size_t k = 0; k < names.size() && k < 3; ++k) c[k] = &log.Channel(names[k]);
    return c;
  };
  const auto pose = channels(x.run.pose);
  const auto ref = channels(x.run.reference);
  const bool has_velocity = !x.run.command.empty() && !x.run.velocity.empty();
  const auto cmd = has_velocity ? channels(x.run.command) : std::array<const std::vector<double>*, 3>{};
  const auto vel = has_velocity ? channels(x.run.velocity) : std::array<const std::vector<double>*, 3>{};
  const std::vector<double>* active = x.read.active.empty() ? nullptr : &log.Channel(x.read.active);
  const std::vector<double>& t = log.time();
  std::size_t dropped = 0;
  for (std::size_t r = 0; r < log.size(); ++r) {
    if (active != nullptr && (*active)[r] == 0.0) continue;
    if (dropped < drop_first) {
      ++dropped;
      continue;
    }
    run.t.push_back(t[r]);
    run.robot.push_back({(*pose[0])[r], (*pose[1])[r], (*pose[2])[r]});
    run.reference.push_back({(*ref[0])[r], (*ref[1])[r], (*ref[2])[r]});
    if (has_velocity) {
      run.command.push_back({(*cmd[0])[r], (*cmd[1])[r], (*cmd[2])[r]});
      run.velocity.push_back({(*vel[0])[r], (*vel[1])[r], (*vel[2])[r]});
    }
  }
  if (run.t.size() < ident::kMinSamples) {
    throw std::invalid_argument(x.where + ": " + prefix + ": only " + std::to_string(run.t.size()) +
                                " active samples in " + x.path +
                                (active ? " (rows with " + x.read.active + " != 0)" : std::string()) +
                                ", expected at least " + std::to_string(ident::kMinSamples));
  }
  control::Trajectory trajectory;
  trajectory.dt = kPointPeriod;
  trajectory.poses = run.trajectory_poses;
  const double needed = trajectory.Duration(run.speed);
  const double span = run.t.back() - run.t.front() + run.period;
  const std::string lasts = x.where + ": " + prefix + ": the run in " + x.path + " lasts " + ShortNumber(span) +
                            " s but its trajectory '" + run.trajectory + "' takes " + ShortNumber(needed) + " s at " +
                            ShortNumber(run.speed) + " m/s";
  if (span < 0.98 * needed - 2.0 * run.period) {
    throw std::invalid_argument(lasts + ": the log is shorter than its trajectory (truncated, or the wrong speed or "
                                        "trajectory?)");
  }
  // Far longer than its trajectory: most likely a time column in the wrong unit (milliseconds
  // read as seconds make a run 1000 times too slow), which would score against the wrong clock.
  constexpr double kMaxLengthFactor = 20.0;
  if (span > kMaxLengthFactor * needed + 10.0) {
    throw std::invalid_argument(lasts + ", " + ShortNumber(span / needed) + " times as long; expected at most " +
                                ShortNumber(kMaxLengthFactor) + " times its trajectory plus 10 s (" +
                                ShortNumber(kMaxLengthFactor * needed + 10.0) +
                                " s; is the time in seconds? a manifest's read.time, e.g. 't / 1000', converts it)");
  }
  return run;
}

ScoredRun ScoreRun(const RecordedRun& run, const TrackingTolerances& tolerances) {
  ScoredRun s;
  s.metrics = ComputeTrackingMetrics(run.robot, run.reference, run.reference, tolerances);
  if (!run.command.empty() && run.command.size() == run.velocity.size()) {
    ClosedLoopFits fits;
    for (int axis = 0; axis < 3; ++axis) {
      std::vector<double> u(run.command.size()), y(run.command.size());
      for (std::size_t k = 0; k < u.size(); ++k) {
        const control::BodyVelocity& c = run.command[k];
        const control::BodyVelocity& v = run.velocity[k];
        u[k] = axis == 0 ? c.v : axis == 1 ? c.vn : c.w;
        y[k] = axis == 0 ? v.v : axis == 1 ? v.vn : v.w;
      }
      ident::ResponseFitOptions o;
      o.min_input_std = axis == 2 ? 0.02 : 0.01;  // rad/s, m/s: below, the axis is not excited
      fits.axes[static_cast<std::size_t>(axis)] = ident::FitFirstOrderResponse(run.period, u, y, o);
    }
    s.closed_loop = fits;
  }
  return s;
}

std::vector<ScoreCurve> BuildCurves(const std::vector<CurveSample>& samples) {
  std::vector<ScoreCurve> curves;
  for (const CurveSample& s : samples) {
    auto it = std::find_if(curves.begin(), curves.end(), [&](const ScoreCurve& c) {
      return c.trajectory == s.trajectory && std::abs(c.speed - s.speed) < 1e-6;
    });
    if (it == curves.end()) {
      curves.push_back({s.trajectory, s.speed, {}, 0, 0, 0.0, 0.0});
      it = curves.end() - 1;
    }
    auto p = std::find_if(it->points.begin(), it->points.end(), [&](const CurvePoint& q) { return q.M == s.M; });
    if (p == it->points.end()) {
      it->points.push_back({s.M, 0.0, 0.0, 0});
      p = it->points.end() - 1;
    }
    p->e_h += s.e_h;
    p->e_h_paper += s.e_h_paper;
    ++p->runs;
  }
  for (ScoreCurve& c : curves) {
    std::sort(c.points.begin(), c.points.end(), [](const CurvePoint& a, const CurvePoint& b) { return a.M < b.M; });
    c.e_h_min = c.e_h_paper_min = std::numeric_limits<double>::infinity();
    for (CurvePoint& p : c.points) {
      p.e_h /= p.runs;
      p.e_h_paper /= p.runs;
      if (p.e_h < c.e_h_min) {
        c.e_h_min = p.e_h;
        c.optimal_M = p.M;
      }
      if (p.e_h_paper < c.e_h_paper_min) {
        c.e_h_paper_min = p.e_h_paper;
        c.optimal_M_paper = p.M;
      }
    }
  }
  return curves;
}

}  // namespace omnitune::evaluation

// omnitune ident DATASET.yaml [-o models.json]: first-order step-response identification.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>

#include "option_values.h"
#include "omnitune/workflow/context.h"
#include "omnitune/workflow/steps.h"
#include "check.h"
#include "omnitune/ident/models.h"
#include "omnitune/common/statistics.h"
#include "omnitune/ident/plot.h"

namespace omnitune::workflow {

namespace {

// "25 of 47 segments used; 16 steps from or to zero left out on purpose (...); 6 others not valid".
std::string SegmentSummary(const ident::IdentReport& report) {
  std::size_t zero = 0;
  for (const auto& s : report.segments) {
    if (!s.valid && (s.reason == "step from zero" || s.reason == "step to zero")) ++zero;
  }
  const std::size_t valid = report.valid_count();
  const std::size_t other = report.segments.size() - valid - zero;
  std::string out = fmt::format("{} of {} segments used", valid, report.segments.size());
  if (zero > 0) {
    out += fmt::format("; {} steps from or to zero left out on purpose from K and tau (the motor's dead zone bends "
                       "them): they give the dead zone instead, see \"dead zone from the wheel steps\"",
                       zero);
  }
  if (other > 0) out += fmt::format("; {} other segment{} not valid, see the table", other, other == 1 ? "" : "s");
  return out;
}

}  // namespace

IdentStepResult RunIdentStep(const IdentStepOptions& o, const GlobalOptions& g) {
  if (!o.plots.empty()) MakePlotsFolder(o.plots);
  IdentStepResult out;
  // Only the channels the fits use are kept: a large log costs those, not every column.
  out.data = LoadDataset(o.manifest, g, ident::LoadOptions{true});
  ident::IdentOptions options;
  options.fit.fit_dead_time = o.dead_time == "fit";
  options.wheel_rule = OptionValue(ident::ParseModelRule(o.wheel_rule), "--wheel-rule", o.wheel_rule, "paper, mean or median");
  options.body_rule = OptionValue(ident::ParseModelRule(o.body_rule), "--body-rule", o.body_rule, "paper, mean or median");
  options.segment.input_limit = o.input_limit;
  options.fit.glitches = OptionValue(ident::ParseGlitchModel(o.glitches), "--glitches", o.glitches, "auto, conserve or reject");
  out.report = ident::Identify(out.data.dataset, out.data.logs, options);
  const ident::IdentReport& report = out.report;
  for (const auto& note : report.notes) Note(g, note);
  {
    // An over-actuated robot: how well one body motion explains the wheel speeds of each step.
    std::vector<double> residuals;
    const ident::SegmentReport* worst = nullptr;
    std::size_t flagged = 0;
    for (const auto& s : report.segments) {
      if (!std::isfinite(s.kinematic_residual) || s.segment.u_after == 0.0) continue;
      residuals.push_back(s.kinematic_residual);
      if (!worst || s.kinematic_residual > worst->kinematic_residual) worst = &s;
      flagged += s.kinematic_residual > ident::kMaxKinematicResidual;
    }
    if (worst) {
      Note(g, fmt::format("kinematic residual of the wheel steps ({} wheels for 3 body velocities): median {:.2f} %, "
                          "largest {:.2f} % ({} at {:.2f} s); {} segment(s) above {:.0f} %",
                          out.data.dataset.robot->size(), 100.0 * common::Median(residuals),
                          100.0 * worst->kinematic_residual, worst->file, worst->segment.t_step,
                          flagged, 100.0 * ident::kMaxKinematicResidual));
      if (flagged > 0) {
        Warn(fmt::format("ident: {} wheel-step segment(s) have wheel speeds no body motion explains (kinematic residual "
                         "above {:.0f} %): a wheel slips, an encoder lies, or the wheels turned off the floor; see "
                         "kinematic_residual in the models file",
                         flagged, 100.0 * ident::kMaxKinematicResidual));
      }
    }
  }
  // The checks of `omnitune check` on these fits: what the data cannot determine, as warnings
  // (ident still fits what it can; check gives the whole table and the exit code).
  {
    const std::vector<CheckFinding> findings = CheckIdentifiability(out.data, report, CheckOptions{});
    std::size_t failed = 0;
    for (const CheckFinding& f : findings) {
      if (f.level != CheckFinding::Level::kFail) continue;
      ++failed;
      Warn("ident: check: " + (f.experiment >= 0 ? "experiment " + std::to_string(f.experiment) + " (" + f.file + ")"
                                                   : std::string("dataset")) +
           ": " + f.check + ": " + f.detail + (f.advice.empty() ? "" : "; " + f.advice));
    }
    if (failed > 0) Warn(fmt::format("ident: check: {} finding(s) say these data cannot determine part of the models "
                                     "(omnitune check {} for the whole table)", failed, o.manifest));
  }
  out.document = ident::ModelsJson(report, out.data.dataset);
  if (!o.plots.empty()) {
    std::size_t pages = 0;
    ident::SegmentPlotOptions plot_options;
    plot_options.segments = o.plot_segments;
    std::unique_ptr<common::Progress> progress;
    plot_options.progress = [&](std::size_t /*done*/, std::size_t total) {
      if (!progress) progress = std::make_unique<common::Progress>(g.quiet, "plots", total, "figures");
      progress->Tick();
    };
    const std::vector<std::string> drawn = ident::PlotSegments(report, o.plots, plot_options);
    progress.reset();  // its closing line before the notes below
    for (const auto& f : drawn) {
      if (std::filesystem::path(f).stem().string().rfind("overview", 0) == 0) ++pages;
    }
    constexpr std::size_t kPerPage = ident::kOverviewTilesPerPage;
    const std::vector<ident::Plot> tiles = ident::SegmentOverviewTiles(report);
    for (std::size_t p = 0; p < pages; ++p) {
      const std::size_t first = p * kPerPage, last = std::min(report.segments.size(), first + kPerPage) - 1;
      const std::string name = pages == 1 ? "overview.png" : fmt::format("overview_{}.png", p + 1);
      out.figures.push_back({(std::filesystem::path(o.plots) / name).string(),
                             fmt::format("Step segments {} to {} (the seg column of the ident table): logged output "
                                         "(blue dots) and fitted first-order response (red) against the time from "
                                         "the step; \"not used\" tiles are left out of the models.{}",
                                         first, last,
                                         p == 0 && o.plot_segments
                                             ? " One larger plot per segment: ident/segment_NNN.png."
                                             : ""),
                             std::vector<ident::Plot>(tiles.begin() + static_cast<std::ptrdiff_t>(first),
                                                      tiles.begin() + static_cast<std::ptrdiff_t>(last + 1))});
    }
    RecordFigures(g, out.figures, o.plots);
    if (o.plot_segments) {
      Note(g, fmt::format("  and {} per-segment plots (segment_NNN.png)", report.segments.size()));
    } else {
      Note(g, "  (one page per segment as well with --plots-segments)");
    }
  }
  return out;
}

void PrintIdent(const IdentStepResult& r, const GlobalOptions& g) {
  if (g.json) {
    std::cout << r.document;
  } else {
    std::cout << ident::ModelsTable(r.report);
  }
}

int FinishIdent(const IdentStepResult& r, const std::string& manifest, const std::string& output,
                const GlobalOptions& g) {
  if (r.report.segments.empty()) {
    std::cerr << "omnitune ident: no step found in the input channels of " << manifest << '\n';
    return kExitRejected;
  }
  if (r.report.valid_count() == 0) {
    std::cerr << "omnitune ident: no valid step segment (" << r.report.segments.size() << " found, none valid); "
              << Displayed(output) << " not written\n";
    return kExitRejected;
  }
  WriteFileAtomic(output, r.document);
  Note(g, "wrote " + output + " (" + SegmentSummary(r.report) + ")");
  return kExitOk;
}


}  // namespace omnitune::workflow

// The omnitune-deadzone/1 document (moved here from apps/cmd_deadzone.cc: every document
// format is built in the module that owns it).
#include "omnitune/ident/deadzone_json.h"

#include <nlohmann/json.hpp>

namespace omnitune::ident {

using common::Median;
using common::Summarise;
using common::SummaryStatistics;

namespace {

nlohmann::json Number(double v, bool present) {
  return present ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json TrialJson(std::size_t experiment, const ExperimentSpec& x,
                         const DeadzoneTrialResult& r) {
  nlohmann::json t = {{"experiment", experiment},
                      {"source", "log"},
                      {"file", x.file},
                      {"motion", DeadzoneGroup(x.has_motion, x.motion)},
                      {"channel", r.channel},
                      {"input", r.input},
                      {"dead_zone", Number(r.dead_zone, r.ok())},
                      {"breakaway", Number(r.breakaway, r.ok())},
                      {"direction", r.direction},
                      {"valid", r.ok()},
                      {"status", ToString(r.status)},
                      {"reason", r.ok() ? "" : r.message},
                      {"notes", r.ok() ? r.message : ""},
                      {"errors", r.errors}};
  t["noise"] = nlohmann::json::array();
  for (const auto& n : r.noise) {
    t["noise"].push_back({{"input", n.input},
                          {"output", n.output},
                          {"offset", n.offset},
                          {"sigma", n.sigma},
                          {"quantum", n.quantum},
                          {"band", n.band},
                          {"samples", n.samples}});
  }
  t["directions"] = nlohmann::json::array();
  for (const auto& d : r.directions) {
    const bool ok = d.status == DeadzoneStatus::kOk;
    t["directions"].push_back({{"sign", d.sign},
                               {"status", ToString(d.status)},
                               {"message", d.message},
                               {"channel", ok ? x.output[d.channel] : ""},
                               {"dead_zone", Number(d.dead_zone, ok)},
                               {"breakaway", Number(d.breakaway, ok)},
                               {"used", d.used},
                               {"errors", d.errors}});
  }
  t["holds"] = nlohmann::json::array();
  for (const auto& h : r.holds) {
    t["holds"].push_back({{"t_start", h.t_start},
                          {"t_end", h.t_end},
                          {"level", h.level},
                          {"response", h.response},
                          {"moving", h.moving},
                          {"zero", h.zero},
                          {"direction", h.direction},
                          {"from_rest", h.from_rest},
                          {"used", h.used},
                          {"moved", h.moved},
                          {"disagrees", h.disagrees}});
  }
  return t;
}

nlohmann::json StatsJson(const SummaryStatistics& s) {
  return {{"n", s.n},           {"mean", s.mean}, {"std", s.std},
          {"median", s.median}, {"min", s.min},   {"max", s.max}};
}

}  // namespace

std::string DeadzoneJson(const DeadzoneDocument& d) {
  nlohmann::json doc;
  doc["format"] = "omnitune-deadzone/1";
  doc["trials"] = nlohmann::json::array();
  for (const auto& t : d.logged) doc["trials"].push_back(TrialJson(t.spec.index, t.spec, t.result));
  for (const auto& row : d.table) {
    doc["trials"].push_back({{"experiment", nullptr},
                             {"source", "table"},
                             {"file", d.table_file},
                             {"line", row.line},
                             {"trial", row.trial},
                             {"motion", control::AxisName(row.motion)},
                             {"channel", ""},
                             {"dead_zone", row.voltage},
                             {"breakaway", nullptr},
                             {"valid", true},
                             {"status", "ok"},
                             {"reason", ""}});
  }
  doc["statistics"] = nlohmann::json::object();
  for (const auto& [group, st] : d.statistics) doc["statistics"][group] = StatsJson(st);
  const CompensationResult& comp = d.compensation;
  if (comp.status != CompensationStatus::kNoTrials) {
    doc["compensation"] = {{"V0", comp.V0},
                           {"Vd", comp.Vd},
                           {"v0_ratio", d.compensation_options.v0_ratio},
                           {"reduction", d.compensation_options.reduction},
                           {"from_motion", comp.from_motion},
                           {"median", comp.median},
                           {"min_dead_zone", comp.min_dead_zone},
                           {"below_all_trials", comp.status == CompensationStatus::kOk}};
  }
  return doc.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

}  // namespace omnitune::ident

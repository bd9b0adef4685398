#include "bag_manifest.h"

#include <stdexcept>

#include "omnitune/common/yaml_reader.h"
#include "omnitune/ident/csv.h"

namespace omnitune::ident {

using common::yaml::Fail;
using common::yaml::Where;

void ParseBagOptions(const std::string& path, const YAML::Node& read, const std::string& prefix, BagOptions& bag) {
  if (const YAML::Node t = read["topic"]) {
    if (!t.IsScalar() || t.Scalar().empty()) Fail(path, t, prefix + ".topic", "expected a topic name such as /motors");
    bag.topic = t.Scalar();
    bag.where = Where(path, t);
  }
  if (const YAML::Node f = read["fields"]) {
    if (!f.IsMap() || f.size() == 0) {
      Fail(path, f, prefix + ".fields", "expected a mapping column: field path, e.g. {t: header.stamp, w1: motors[0].speed}");
    }
    bag.fields.clear();
    bag.field_where.clear();
    for (const auto& kv : f) {
      const std::string name = kv.first.as<std::string>();
      if (!IsIdentifier(name)) {
        Fail(path, kv.first, prefix + ".fields." + name, "expected a column name [A-Za-z_][A-Za-z0-9_]*");
      }
      if (!kv.second.IsScalar()) Fail(path, kv.second, prefix + ".fields." + name, "expected a field path");
      bag.fields.emplace_back(name, kv.second.Scalar());
      bag.field_where.push_back(Where(path, kv.second));
    }
    if (bag.where.empty()) bag.where = Where(path, f);
  }
  if (const YAML::Node j = read["join"]) {
    const std::string key = prefix + ".join";
    if (!j.IsMap()) Fail(path, j, key, "expected a mapping {topic: /odom, time: t_odom, fields: {t_odom: header.stamp, ...}}");
    for (const auto& kv : j) {
      const std::string k = kv.first.as<std::string>();
      if (k != "topic" && k != "fields" && k != "time") Fail(path, kv.first, key + "." + k, "unknown key, expected topic, time or fields");
    }
    BagOptions second;
    if (!j["topic"]) Fail(path, j, key + ".topic", "missing, expected the topic to join (e.g. /odom)");
    if (!j["fields"]) Fail(path, j, key + ".fields", "missing, expected its fields with its time, e.g. {t_odom: header.stamp}");
    ParseBagOptions(path, j, key, second);  // its topic and fields (a join inside is refused above)
    BagJoin join;
    join.topic = second.topic;
    join.fields = second.fields;
    join.where = Where(path, j);
    join.field_where = second.field_where;
    if (j["time"]) {
      if (!j["time"].IsScalar()) Fail(path, j["time"], key + ".time", "expected the name of one of its fields");
      join.time = j["time"].Scalar();
    }
    bool found = false;
    for (const auto& [name, field] : join.fields) found = found || name == join.time;
    if (!found) {
      Fail(path, j["time"] ? j["time"] : j, key + ".time",
           "found '" + join.time + "', expected one of its fields (its time column, e.g. t_odom: header.stamp)");
    }
    bag.join = {join};
  }
}

}  // namespace omnitune::ident

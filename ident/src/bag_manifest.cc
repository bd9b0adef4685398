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
}

}  // namespace omnitune::ident

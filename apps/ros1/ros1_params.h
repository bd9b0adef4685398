#pragma once
// The ROS 1 parameter server's view of an `omnitune export --format ros1` file: the XmlRpc tree
// that `rosparam load` builds, flattened into omnitune::control's ConfigTable with each value's
// XmlRpc type, so the runtime's one mapping (RuntimeConfigFromTable) checks it like a file.
#include <xmlrpcpp/XmlRpcValue.h>

#include <set>
#include <stdexcept>
#include <string>

#include "omnitune/control/runtime_file.h"

namespace omnitune::ros1 {

inline control::ConfigScalar ScalarOf(XmlRpc::XmlRpcValue& v) {
  control::ConfigScalar s;
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeDouble:
      s.type = control::ConfigType::kDouble;
      s.text = control::FormatRuntimeDouble(static_cast<double>(v));
      break;
    case XmlRpc::XmlRpcValue::TypeInt:
      s.type = control::ConfigType::kInt;
      s.text = std::to_string(static_cast<int>(v));
      break;
    case XmlRpc::XmlRpcValue::TypeBoolean:
      s.type = control::ConfigType::kBool;
      s.text = static_cast<bool>(v) ? "true" : "false";
      break;
    case XmlRpc::XmlRpcValue::TypeString:
      s.type = control::ConfigType::kString;
      s.text = static_cast<std::string>(v);
      break;
    default:
      s.type = control::ConfigType::kNull;
      s.text = v.toXml();
  }
  return s;
}

// Flattens `value` (a struct) into dotted keys; top-level names in `skip` (the node's own
// options) are left out.
inline void Flatten(XmlRpc::XmlRpcValue& value, const std::string& prefix, control::ConfigTable* table,
                    const std::set<std::string>& skip = {}) {
  for (auto& [name, child] : value) {
    if (prefix.empty() && skip.count(name)) continue;
    const std::string key = prefix.empty() ? name : prefix + "." + name;
    if (child.getType() == XmlRpc::XmlRpcValue::TypeStruct) {
      Flatten(child, key, table);
      continue;
    }
    control::ConfigEntry e;
    if (child.getType() == XmlRpc::XmlRpcValue::TypeArray) {
      e.is_list = true;
      for (int i = 0; i < child.size(); ++i) e.items.push_back(ScalarOf(child[i]));
    } else {
      e.items.push_back(ScalarOf(child));
    }
    (*table)[key] = e;
  }
}

}  // namespace omnitune::ros1

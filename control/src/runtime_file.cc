#include "omnitune/control/runtime_file.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <cstdlib>
#include <functional>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <utility>

namespace omnitune::control {

namespace {

// ---------------------------------------------------------------------------------------------
// The schema: every key of the runtime file, in the order the writers emit it.

enum class Kind { kText, kDouble, kInt, kBool, kEnum, kDoubleList, kIntList };

struct Field {
  std::string key;     // dotted key of the YAML / JSON tree
  std::string header;  // name after "<prefix>_" in the header
  Kind kind = Kind::kDouble;
  bool required = true;
  std::string comment;  // meaning and unit (header comments)
  double* d = nullptr;
  int* i = nullptr;  // kInt, kBool (0/1), kEnum (the library's value)
  std::string* s = nullptr;
  std::vector<double>* dl = nullptr;
  std::vector<int>* il = nullptr;
  std::vector<std::pair<std::string, int>> spellings;  // kEnum: spelling -> library value
  bool header_only = false;  // not in the YAML / JSON tree
  bool yaml_only = false;    // not a header constant (generator strings)
  bool derived = false;      // written for convenience, checked on reading
};


// Values that have no field of their own in RuntimeConfig (enums as int, bools as int, the
// window table as two lists, the derived gains, header-only and writer-only strings).
struct Scratch {
  std::string format = kRuntimeFormat;
  std::string tool = "omnitune", version, source;
  int num_wheels = 0;
  int mode = 0;
  // The bool and enum runtime settings as ints, by their index in RuntimeSettingSpecs().
  std::vector<int> setting_ints = std::vector<int>(RuntimeSettingSpecs().size(), 0);
  std::vector<double> speeds;
  std::vector<int> ms;
  double ff[3][2] = {};

  void From(const RuntimeConfig& c) {
    num_wheels = static_cast<int>(c.robot.wheel_angles_deg.size());
    const auto& specs = RuntimeSettingSpecs();
    for (std::size_t k = 0; k < specs.size(); ++k) setting_ints[k] = static_cast<int>(SettingValue(specs[k], c.settings));
    mode = static_cast<int>(c.feedforward.mode);
    speeds.clear();
    ms.clear();
    for (const auto& e : c.feedforward.window_sizes) {
      speeds.push_back(e.speed);
      ms.push_back(e.M);
    }
    const PoseAxisConfig* axes[3] = {&c.pose.axes[0], &c.pose.axes[1], &c.pose.axes[2]};
    for (int a = 0; a < 3; ++a) {
      ff[a][0] = 1.0 / axes[a]->K;
      ff[a][1] = axes[a]->tau / axes[a]->K;
    }
  }
};

std::vector<Field> Fields(RuntimeConfig& c, Scratch& s) {
  std::vector<Field> f;
  const auto dbl = [&](std::string key, std::string header, double* p, bool required, std::string comment) {
    Field x;
    x.key = std::move(key), x.header = std::move(header), x.kind = Kind::kDouble, x.required = required;
    x.comment = std::move(comment), x.d = p;
    f.push_back(std::move(x));
  };
  const auto integer = [&](std::string key, std::string header, Kind kind, int* p, bool required, std::string comment) {
    Field x;
    x.key = std::move(key), x.header = std::move(header), x.kind = kind, x.required = required;
    x.comment = std::move(comment), x.i = p;
    f.push_back(std::move(x));
  };
  const auto text = [&](std::string key, std::string* p, bool yaml_only) {
    Field x;
    x.key = key, x.header = key, x.kind = Kind::kText, x.required = !yaml_only, x.s = p, x.yaml_only = yaml_only;
    x.comment = "runtime file format";
    f.push_back(std::move(x));
  };
  const auto list = [&](std::string key, std::string header, std::vector<double>* p, bool required, std::string comment) {
    Field x;
    x.key = std::move(key), x.header = std::move(header), x.kind = Kind::kDoubleList, x.required = required;
    x.comment = std::move(comment), x.dl = p;
    f.push_back(std::move(x));
  };
  const auto enumeration = [&](std::string key, std::string header, int* p, std::vector<std::pair<std::string, int>> sp,
                               std::string comment) {
    Field x;
    x.key = std::move(key), x.header = std::move(header), x.kind = Kind::kEnum, x.required = false;
    x.comment = std::move(comment), x.i = p, x.spellings = std::move(sp);
    f.push_back(std::move(x));
  };
  // The runtime settings of one anchor, in table order.
  const auto settings = [&](SettingAnchor anchor) {
    const auto& specs = RuntimeSettingSpecs();
    for (std::size_t k = 0; k < specs.size(); ++k) {
      const SettingSpec& spec = specs[k];
      if (spec.anchor != anchor) continue;
      switch (spec.type) {
        case SettingSpec::Type::kDouble:
          dbl(spec.runtime_key, spec.header, &(c.settings.*spec.real), false, spec.comment);
          break;
        case SettingSpec::Type::kInt:
          integer(spec.runtime_key, spec.header, Kind::kInt, &(c.settings.*spec.integer), false, spec.comment);
          break;
        case SettingSpec::Type::kBool:
          integer(spec.runtime_key, spec.header, Kind::kBool, &s.setting_ints[k], false, spec.comment);
          break;
        case SettingSpec::Type::kEnum:
          enumeration(spec.runtime_key, spec.header, &s.setting_ints[k], spec.spellings, spec.comment);
          break;
      }
    }
  };
  text("format", &s.format, false);
  text("generator.tool", &s.tool, true);
  text("generator.version", &s.version, true);
  text("generator.source", &s.source, true);
  integer("robot.num_wheels", "num_wheels", Kind::kInt, &s.num_wheels, false, "number of wheels");
  f.back().header_only = true;
  list("robot.wheel_angles_deg", "wheel_angles_deg", &c.robot.wheel_angles_deg, true, "wheel mounting angles [deg]");
  list("robot.wheel_distance", "wheel_distance", &c.robot.wheel_distance, true, "centre to wheel [m]");
  list("robot.wheel_diameter", "wheel_diameter", &c.robot.wheel_diameter, true, "wheel diameter [m]");
  list("robot.wheel_signs", "wheel_signs", &c.robot.wheel_signs, true, "measured wheel-speed sign (+1 / -1)");
  list("robot.roller_angles_deg", "roller_angles_deg", &c.robot.roller_angles_deg, false,
       "mecanum only: floor roller from the axle [deg]; the wheels (front-left, front-right, rear-left, "
       "rear-right) at the angles and distances above roll along X");
  dbl("wheel_pi.Kc", "wheel_pi_Kc", &c.wheel_pi.Kc, true, "proportional gain [V/(rad/s)]");
  dbl("wheel_pi.Ti", "wheel_pi_Ti", &c.wheel_pi.Ti, true, "integral time [s]");
  dbl("wheel_pi.period", "wheel_pi_period", &c.wheel_pi.period, true, "loop period [s]");
  dbl("wheel_pi.v_max", "wheel_pi_v_max", &c.wheel_pi.v_max, true, "voltage saturation [V]");
  settings(SettingAnchor::kWheelPi);
  dbl("wheel_pi.K", "wheel_pi_K", &c.wheel_pi.K, false, "wheel model gain [(rad/s)/V] (informational)");
  dbl("wheel_pi.tau", "wheel_pi_tau", &c.wheel_pi.tau, false, "wheel model time constant [s] (informational)");
  dbl("wheel_pi.L", "wheel_pi_L", &c.wheel_pi.L, false, "wheel model dead time [s] (informational)");
  dbl("wheel_pi.tau_cl", "wheel_pi_tau_cl", &c.wheel_pi.tau_cl, false, "closed-loop time constant [s] (informational)");
  dbl("dead_zone.V0", "dead_zone_V0", &c.dead_zone.V0, true, "motor dead zone [V] (paper Algorithm 1)");
  dbl("dead_zone.Vd", "dead_zone_Vd", &c.dead_zone.Vd, true, "reduced dead zone [V]");
  dbl("pose.period", "pose_period", &c.pose.period, true, "loop period [s]");
  dbl("pose.settling_time", "pose_settling_time", &c.pose.settling_time, false, "design settling time [s] (informational)");
  settings(SettingAnchor::kPose);
  const auto& names = kAxisNames;
  PoseAxisConfig* axes[3] = {&c.pose.axes[0], &c.pose.axes[1], &c.pose.axes[2]};
  for (int a = 0; a < 3; ++a) {
    const std::string k = std::string("pose.") + names[a] + ".", h = std::string("pose_") + names[a] + "_";
    const std::string unit = a == 2 ? "(rad/s)/rad" : "(m/s)/m";
    dbl(k + "Kc", h + "Kc", &axes[a]->Kc, true, "PD proportional gain [" + unit + "]");
    dbl(k + "Td", h + "Td", &axes[a]->Td, true, "PD derivative time [s]");
    dbl(k + "K", h + "K", &axes[a]->K, true, "body model gain [-] (feed-forward, eq. 9)");
    dbl(k + "tau", h + "tau", &axes[a]->tau, true, "body model time constant [s] (feed-forward, eq. 9)");
    dbl(k + "ff_velocity_gain", h + "ff_velocity_gain", &s.ff[a][0], false, "1 / K [-] (derived)");
    f.back().derived = true;
    dbl(k + "ff_acceleration_gain", h + "ff_acceleration_gain", &s.ff[a][1], false, "tau / K [s] (derived)");
    f.back().derived = true;
  }
  enumeration("feedforward.mode", "feedforward_mode", &s.mode,
              EnumSpellings({FeedForwardMode::kFull, FeedForwardMode::kVelocity, FeedForwardMode::kNone, FeedForwardMode::kPaper}),
              "feed-forward mode");
  f.back().required = true;
  dbl("feedforward.time_window", "feedforward_time_window", &c.feedforward.time_window, true, "future window [s]");
  settings(SettingAnchor::kFeedforward);
  dbl("feedforward.point_spacing", "feedforward_point_spacing", &c.feedforward.point_spacing, true,
      "trajectory point spacing at the nominal speed [m]");
  list("feedforward.window_speeds", "window_speeds", &s.speeds, false, "nominal speeds of the window table [m/s]");
  {
    Field x;
    x.key = "feedforward.window_M", x.header = "window_M", x.kind = Kind::kIntList, x.required = false;
    x.comment = "future-window size M at each speed [points]", x.il = &s.ms;
    f.push_back(std::move(x));
  }
  settings(SettingAnchor::kWindowRule);
  settings(SettingAnchor::kTrajectory);
  return f;
}

// ---------------------------------------------------------------------------------------------
// Errors

[[noreturn]] void Fail(const std::string& source, int line, int column, const std::string& key, const std::string& what) {
  std::string where = source;
  if (line > 0) where += ":" + std::to_string(line) + (column > 0 ? ":" + std::to_string(column) : "");
  throw std::invalid_argument(where + ": " + (key.empty() ? "" : key + ": ") + what);
}

std::string Describe(const ConfigScalar& v) {
  switch (v.type) {
    case ConfigType::kString:
      return "the string '" + v.text + "'";
    case ConfigType::kNull:
      return "nothing";
    default:
      return "'" + v.text + "'";
  }
}

// ---------------------------------------------------------------------------------------------
// Numbers

bool ParseDouble(std::string_view t, double* out) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), *out);
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

bool ParseInt(std::string_view t, long* out) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), *out);
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (static_cast<unsigned char>(ch) < 0x20) {
      out += ' ';
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

// ---------------------------------------------------------------------------------------------
// Typed access to a table entry

struct Getter {
  const std::string& source;

  [[noreturn]] void Bad(const ConfigScalar& v, const std::string& key, const std::string& expected) const {
    Fail(source, v.line, v.column, key, "found " + Describe(v) + ", expected " + expected);
  }

  const ConfigScalar& Scalar(const ConfigEntry& e, const std::string& key, const std::string& expected) const {
    if (e.is_list) Fail(source, e.line, e.column, key, "found a list, expected " + expected);
    return e.items.front();
  }

  double Double(const ConfigScalar& v, const std::string& key) const {
    double x = 0.0;
    const bool numeric = v.type == ConfigType::kDouble || v.type == ConfigType::kInt || v.type == ConfigType::kUntyped;
    if (!numeric || !ParseDouble(v.text, &x) || !std::isfinite(x)) Bad(v, key, "a finite number");
    return x;
  }

  int Int(const ConfigScalar& v, const std::string& key) const {
    long x = 0;
    const bool integral = v.type == ConfigType::kInt || v.type == ConfigType::kUntyped;
    if (!integral || !ParseInt(v.text, &x) || x < -1000000 || x > 1000000) Bad(v, key, "an integer");
    return static_cast<int>(x);
  }

  int Bool(const ConfigScalar& v, const std::string& key) const {
    if (v.type == ConfigType::kBool || v.type == ConfigType::kUntyped) {
      if (v.text == "true" || v.text == "True") return 1;
      if (v.text == "false" || v.text == "False") return 0;
    }
    if ((v.type == ConfigType::kInt || v.type == ConfigType::kUntyped) && (v.text == "0" || v.text == "1")) {
      return v.text == "1" ? 1 : 0;
    }
    Bad(v, key, "true or false");
  }

  std::string Text(const ConfigScalar& v, const std::string& key) const {
    if (v.type != ConfigType::kString && v.type != ConfigType::kUntyped) Bad(v, key, "a string");
    return v.text;
  }

  int Enum(const ConfigScalar& v, const Field& f) const {
    std::string list;
    for (const auto& [name, value] : f.spellings) {
      list += (list.empty() ? "" : ", ") + name;
      if ((v.type == ConfigType::kString || v.type == ConfigType::kUntyped) && v.text == name) return value;
    }
    long x = 0;
    if ((v.type == ConfigType::kInt || v.type == ConfigType::kUntyped) && ParseInt(v.text, &x)) {
      for (const auto& sp : f.spellings) {
        if (sp.second == x) return sp.second;
      }
    }
    Bad(v, f.key, "one of " + list);
  }

  void Read(const ConfigEntry& e, const Field& f) const {
    switch (f.kind) {
      case Kind::kText:
        *f.s = Text(Scalar(e, f.key, "a string"), f.key);
        break;
      case Kind::kDouble:
        *f.d = Double(Scalar(e, f.key, "a number"), f.key);
        break;
      case Kind::kInt:
        *f.i = Int(Scalar(e, f.key, "an integer"), f.key);
        break;
      case Kind::kBool:
        *f.i = Bool(Scalar(e, f.key, "true or false"), f.key);
        break;
      case Kind::kEnum:
        *f.i = Enum(Scalar(e, f.key, "a name"), f);
        break;
      case Kind::kDoubleList:
      case Kind::kIntList: {
        const bool ints = f.kind == Kind::kIntList;
        if (!e.is_list) Bad(e.items.front(), f.key, ints ? "a list of integers" : "a list of numbers");
        if (ints) f.il->clear(); else f.dl->clear();
        for (std::size_t k = 0; k < e.items.size(); ++k) {
          const std::string key = f.key + "[" + std::to_string(k) + "]";
          if (ints) {
            f.il->push_back(Int(e.items[k], key));
          } else {
            f.dl->push_back(Double(e.items[k], key));
          }
        }
        break;
      }
    }
  }
};

std::string BaseKey(const std::string& key, std::size_t* index) {
  const std::size_t b = key.find('[');
  if (b == std::string::npos) return key;
  *index = static_cast<std::size_t>(std::strtoul(key.c_str() + b + 1, nullptr, 10));
  return key.substr(0, b);
}

// ---------------------------------------------------------------------------------------------
// YAML subset: block mappings, scalar values (plain, "double" or 'single' quoted), flow lists of
// scalars, # comments. That is what the writers below emit and what hand edits of it keep.

struct Cursor {
  const std::string& source;
  int line;
};

ConfigScalar YamlScalar(const Cursor& at, const std::string& text, int column, const std::string& key) {
  ConfigScalar v;
  v.line = at.line;
  v.column = column;
  if (text.empty() || text == "~" || text == "null") {
    v.type = ConfigType::kNull;
    return v;
  }
  const char q = text.front();
  if (q == '"' || q == '\'') {
    std::string out;
    std::size_t k = 1;
    for (; k < text.size(); ++k) {
      const char ch = text[k];
      if (q == '\'' && ch == '\'' && k + 1 < text.size() && text[k + 1] == '\'') {
        out += '\'';
        ++k;
      } else if (q == '"' && ch == '\\' && k + 1 < text.size()) {
        const char e = text[++k];
        out += e == 'n' ? '\n' : e == 't' ? '\t' : e;
      } else if (ch == q) {
        break;
      } else {
        out += ch;
      }
    }
    if (k != text.size() - 1) Fail(at.source, at.line, column, key, "found " + text + ", expected one quoted string");
    v.type = ConfigType::kString;
    v.text = out;
    return v;
  }
  if (std::string("[]{}&*!|>%@`").find(q) != std::string::npos) {
    Fail(at.source, at.line, column, key,
         "found '" + text + "', expected a plain or quoted scalar (the runtime reader takes block mappings, scalars and "
         "[a, b] lists)");
  }
  v.text = text;
  return v;
}

std::string Trim(const std::string& s, std::size_t* lead = nullptr) {
  const std::size_t a = s.find_first_not_of(" \t");
  if (a == std::string::npos) {
    if (lead) *lead = s.size();
    return "";
  }
  const std::size_t b = s.find_last_not_of(" \t");
  if (lead) *lead = a;
  return s.substr(a, b - a + 1);
}

ConfigTable ParseYaml(const std::string& text, const std::string& source) {
  ConfigTable table;
  struct Frame {
    int indent;
    std::string key;
    int child_indent = -1;
    int line = 0, column = 0;
  };
  std::vector<Frame> stack;
  const auto close = [&](const Frame& fr) {
    if (fr.child_indent < 0) {  // `key:` with nothing below: a null value
      ConfigEntry e;
      e.line = fr.line, e.column = fr.column;
      ConfigScalar v;
      v.type = ConfigType::kNull, v.line = fr.line, v.column = fr.column;
      e.items.push_back(v);
      table[fr.key] = e;
    }
  };
  std::istringstream in(text);
  std::string raw;
  int line_no = 0;
  int previous_leaf_indent = -1;
  while (std::getline(in, raw)) {
    ++line_no;
    const Cursor at{source, line_no};
    if (!raw.empty() && raw.back() == '\r') raw.pop_back();
    // Strip a comment: '#' at the start or after a blank, outside quotes.
    char quote = 0;
    for (std::size_t k = 0; k < raw.size(); ++k) {
      const char ch = raw[k];
      if (quote) {
        if (ch == quote) quote = 0;
      } else if (ch == '"' || ch == '\'') {
        quote = ch;
      } else if (ch == '#' && (k == 0 || raw[k - 1] == ' ' || raw[k - 1] == '\t')) {
        raw.resize(k);
        break;
      }
    }
    std::size_t lead = 0;
    const std::string content = Trim(raw, &lead);
    if (content.empty() || content == "---") continue;
    if (raw.substr(0, lead).find('\t') != std::string::npos) {
      Fail(source, line_no, static_cast<int>(lead) + 1, "", "found a tab in the indentation, expected spaces");
    }
    const int indent = static_cast<int>(lead);
    if (content.front() == '-' && (content.size() == 1 || content[1] == ' ')) {
      Fail(source, line_no, indent + 1, "", "found a block list item, expected key: value (write lists as [a, b])");
    }
    // The key: up to the first ':' followed by a blank or the end of the line.
    std::size_t colon = std::string::npos;
    for (std::size_t k = 0; k < content.size(); ++k) {
      if (content[k] == ':' && (k + 1 == content.size() || content[k + 1] == ' ')) {
        colon = k;
        break;
      }
    }
    if (colon == std::string::npos || colon == 0) {
      Fail(source, line_no, indent + 1, "", "found '" + content + "', expected key: value");
    }
    std::string key = Trim(content.substr(0, colon));
    if (key.size() >= 2 && (key.front() == '"' || key.front() == '\'') && key.back() == key.front()) {
      key = key.substr(1, key.size() - 2);
    }
    while (!stack.empty() && stack.back().indent >= indent) {
      close(stack.back());
      stack.pop_back();
    }
    if (previous_leaf_indent >= 0 && indent > previous_leaf_indent &&
        (stack.empty() || stack.back().child_indent != indent)) {
      Fail(source, line_no, indent + 1, key, "unexpected indentation");
    }
    if (!stack.empty()) {
      Frame& parent = stack.back();
      if (parent.child_indent < 0) parent.child_indent = indent;
      if (parent.child_indent != indent) Fail(source, line_no, indent + 1, key, "inconsistent indentation");
    }
    const std::string full = stack.empty() ? key : stack.back().key + "." + key;
    if (table.count(full)) Fail(source, line_no, indent + 1, full, "duplicate key");
    std::size_t value_lead = 0;
    const std::string rest = content.substr(colon + 1);
    const std::string value = Trim(rest, &value_lead);
    const int value_col = indent + static_cast<int>(colon + 1 + value_lead) + 1;
    if (value.empty()) {
      stack.push_back({indent, full, -1, line_no, indent + 1});
      previous_leaf_indent = -1;
      continue;
    }
    previous_leaf_indent = indent;
    ConfigEntry e;
    e.line = line_no;
    e.column = value_col;
    if (value.front() == '[') {
      if (value.back() != ']') Fail(source, line_no, value_col, full, "found '" + value + "', expected a list [a, b, ...]");
      e.is_list = true;
      const std::string inner = value.substr(1, value.size() - 2);
      if (!Trim(inner).empty()) {
        std::size_t start = 0;
        char q = 0;
        for (std::size_t k = 0; k <= inner.size(); ++k) {
          if (k < inner.size() && q) {
            if (inner[k] == q) q = 0;
            continue;
          }
          if (k < inner.size() && (inner[k] == '"' || inner[k] == '\'')) {
            q = inner[k];
            continue;
          }
          if (k == inner.size() || inner[k] == ',') {
            std::size_t item_lead = 0;
            const std::string item = Trim(inner.substr(start, k - start), &item_lead);
            const int col = value_col + 1 + static_cast<int>(start + item_lead);
            if (item.empty()) Fail(source, line_no, col, full, "found an empty list item, expected a value");
            e.items.push_back(YamlScalar(at, item, col, full));
            start = k + 1;
          }
        }
      }
    } else {
      e.items.push_back(YamlScalar(at, value, value_col, full));
    }
    table[full] = e;
  }
  while (!stack.empty()) {
    close(stack.back());
    stack.pop_back();
  }
  return table;
}

// The ROS wrapping (`node: ros__parameters:` or `namespace:`) is what precedes `wheel_pi.`.
ConfigTable StripRoot(const ConfigTable& table, const std::string& source) {
  std::set<std::string> roots;
  const std::string anchor = "wheel_pi.";
  for (const auto& [key, entry] : table) {
    for (std::size_t at = key.find(anchor); at != std::string::npos; at = key.find(anchor, at + 1)) {
      if (at == 0 || key[at - 1] == '.') {
        roots.insert(key.substr(0, at));
        break;
      }
    }
  }
  if (roots.empty()) Fail(source, 0, 0, "wheel_pi", "missing (no omnitune runtime parameters in the file)");
  if (roots.size() > 1) {
    std::string list;
    for (const auto& r : roots) list += (list.empty() ? "'" : ", '") + r.substr(0, r.empty() ? 0 : r.size() - 1) + "'";
    Fail(source, 0, 0, "", "found several parameter trees (" + list + "), expected one");
  }
  const std::string root = *roots.begin();
  ConfigTable out;
  for (const auto& [key, entry] : table) {
    if (key.compare(0, root.size(), root) != 0) {
      Fail(source, entry.line, entry.column, key,
           "unknown key, expected the parameters under '" + root.substr(0, root.size() - 1) + "' only");
    }
    out[key.substr(root.size())] = entry;
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// JSON

struct JsonParser {
  const std::string& text;
  const std::string& source;
  ConfigTable table;
  std::size_t pos = 0;

  std::vector<std::size_t> line_starts;  // offsets of the first character of each line

  void Where(std::size_t at, int* line, int* column) const {
    const auto it = std::upper_bound(line_starts.begin(), line_starts.end(), at);
    const auto index = static_cast<std::size_t>(it - line_starts.begin()) - 1;
    *line = static_cast<int>(index) + 1;
    *column = static_cast<int>(at - line_starts[index]) + 1;
  }

  [[noreturn]] void Error(const std::string& key, const std::string& what) const {
    int line = 0, column = 0;
    Where(pos, &line, &column);
    Fail(source, line, column, key, what);
  }

  void Blank() {
    while (pos < text.size() && std::isspace(static_cast<unsigned char>(text[pos]))) ++pos;
  }

  std::string String(const std::string& key) {
    ++pos;  // opening quote
    std::string out;
    while (pos < text.size() && text[pos] != '"') {
      char ch = text[pos++];
      if (ch == '\\') {
        if (pos >= text.size()) break;
        const char e = text[pos++];
        switch (e) {
          case 'n': ch = '\n'; break;
          case 't': ch = '\t'; break;
          case 'r': ch = '\r'; break;
          case 'b': ch = '\b'; break;
          case 'f': ch = '\f'; break;
          case 'u':
            if (pos + 4 > text.size()) Error(key, "found a short \\u escape, expected 4 hex digits");
            ch = static_cast<char>(std::strtol(text.substr(pos, 4).c_str(), nullptr, 16) & 0x7f);
            pos += 4;
            break;
          default: ch = e;
        }
      }
      out += ch;
    }
    if (pos >= text.size()) Error(key, "found the end of the text, expected the closing '\"' of a string");
    ++pos;
    return out;
  }

  ConfigScalar Scalar(const std::string& key) {
    ConfigScalar v;
    Where(pos, &v.line, &v.column);
    if (pos >= text.size()) Error(key, "found the end of the text, expected a value");
    const char ch = text[pos];
    if (ch == '"') {
      v.type = ConfigType::kString;
      v.text = String(key);
      return v;
    }
    const std::size_t start = pos;
    while (pos < text.size() && (std::isalnum(static_cast<unsigned char>(text[pos])) || text[pos] == '-' ||
                                 text[pos] == '+' || text[pos] == '.')) {
      ++pos;
    }
    v.text = text.substr(start, pos - start);
    if (v.text == "true" || v.text == "false") {
      v.type = ConfigType::kBool;
    } else if (v.text == "null") {
      v.type = ConfigType::kNull;
    } else {
      double x = 0.0;
      if (!ParseDouble(v.text, &x)) {
        pos = start;
        Error(key, "found '" + (v.text.empty() ? std::string(1, ch) : v.text) + "', expected a JSON value");
      }
    }
    return v;
  }

  void Value(const std::string& key) {
    Blank();
    if (pos >= text.size()) Error(key, "found the end of the text, expected a value");
    ConfigEntry e;
    Where(pos, &e.line, &e.column);
    if (text[pos] == '{') {
      Object(key);
      return;
    }
    if (Eat('[')) {
      e.is_list = true;
      if (!Eat(']')) {
        do {
          Blank();
          if (pos < text.size() && (text[pos] == '{' || text[pos] == '[')) {
            Error(key, "found a nested list or object, expected a list of numbers or strings");
          }
          e.items.push_back(Scalar(key));
        } while (Eat(','));
        if (!Eat(']')) Error(key, "expected ',' or ']' in a list");
      }
    } else {
      e.items.push_back(Scalar(key));
    }
    if (table.count(key)) Error(key, "duplicate key");
    table[key] = e;
  }

  // Skips blanks; consumes `c` if it is next.
  bool Eat(char c) {
    Blank();
    if (pos >= text.size() || text[pos] != c) return false;
    ++pos;
    return true;
  }

  void Object(const std::string& prefix) {
    ++pos;  // '{'
    if (Eat('}')) return;
    std::string key = prefix;
    do {
      Blank();
      if (pos >= text.size() || text[pos] != '"') Error(prefix, "expected a quoted key");
      const std::string name = String(prefix);
      key = prefix.empty() ? name : prefix + "." + name;
      if (!Eat(':')) Error(key, "expected ':' after the key");
      Value(key);
    } while (Eat(','));
    if (!Eat('}')) Error(key, "expected ',' or '}' after the value");
  }

  ConfigTable Parse() {
    line_starts = {0};
    for (std::size_t k = 0; k < text.size(); ++k) {
      if (text[k] == '\n') line_starts.push_back(k + 1);
    }
    Blank();
    if (pos >= text.size() || text[pos] != '{') Error("", "expected a JSON object");
    Object("");
    Blank();
    if (pos != text.size()) Error("", "found text after the JSON object, expected the end");
    return std::move(table);
  }
};

// ---------------------------------------------------------------------------------------------
// Header: `<PREFIX>_CONST <type> <prefix>_<name>[N] = <value>;` and `#define <PREFIX>_<NAME> <int>`.

struct Token {
  std::string text;
  int line = 0, column = 0;
  bool string = false;
};

std::string Upper(std::string s) {
  for (char& ch : s) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  return s;
}

ConfigTable ParseHeader(const std::string& text, const std::string& source, const std::string& prefix) {
  // Enum names: "<PREFIX>_<HEADER NAME>_<SPELLING>" -> (header name, library value).
  RuntimeConfig dummy;
  Scratch scratch;
  std::map<std::string, std::pair<const Field*, int>> enum_names;
  const std::vector<Field> fields = Fields(dummy, scratch);
  std::map<std::string, const Field*> by_header;
  for (const Field& f : fields) {
    if (f.yaml_only) continue;
    by_header[prefix + "_" + f.header] = &f;
    for (const auto& [name, value] : f.spellings) enum_names[Upper(prefix + "_" + f.header + "_" + name)] = {&f, value};
  }
  std::map<std::string, int> macros;
  std::vector<Token> tokens;
  int line = 1;
  std::size_t line_start = 0;
  bool line_begin = true;
  for (std::size_t k = 0; k < text.size();) {
    const char ch = text[k];
    const int column = static_cast<int>(k - line_start) + 1;
    if (ch == '\n') {
      ++line, ++k, line_start = k, line_begin = true;
      continue;
    }
    if (std::isspace(static_cast<unsigned char>(ch))) {
      ++k;
      continue;
    }
    if (ch == '/' && k + 1 < text.size() && text[k + 1] == '/') {
      while (k < text.size() && text[k] != '\n') ++k;
      continue;
    }
    if (ch == '/' && k + 1 < text.size() && text[k + 1] == '*') {
      const std::size_t end = text.find("*/", k + 2);
      if (end == std::string::npos) Fail(source, line, column, "", "found an unterminated comment");
      for (; k < end + 2; ++k) {
        if (text[k] == '\n') ++line, line_start = k + 1;
      }
      continue;
    }
    if (ch == '#' && line_begin) {
      std::size_t end = text.find('\n', k);
      if (end == std::string::npos) end = text.size();
      std::istringstream directive(text.substr(k + 1, end - k - 1));
      std::string word, name, value, more;
      directive >> word >> name >> value;
      if (word == "define" && enum_names.count(name)) {
        const auto& [field, expected] = enum_names[name];
        long x = 0;
        if (!ParseInt(value, &x) || (directive >> more)) {
          Fail(source, line, column, name, "found '" + value + "', expected an integer");
        }
        if (x != expected) {
          Fail(source, line, column, name,
               "found " + value + ", expected " + std::to_string(expected) + " (the library's value of " + field->key +
                   " = " + name.substr(prefix.size() + field->header.size() + 2) + ")");
        }
        macros[name] = expected;
      }
      k = end;
      continue;
    }
    line_begin = false;
    Token t;
    t.line = line, t.column = column;
    if (ch == '"') {
      std::size_t e = k + 1;
      while (e < text.size() && text[e] != '"' && text[e] != '\n') e += text[e] == '\\' ? std::size_t{2} : std::size_t{1};
      if (e >= text.size() || text[e] != '"') Fail(source, line, column, "", "found an unterminated string");
      t.text = text.substr(k + 1, e - k - 1);
      t.string = true;
      k = e + 1;
    } else if (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '+' || ch == '.') {
      std::size_t e = k + 1;
      while (e < text.size() && (std::isalnum(static_cast<unsigned char>(text[e])) || text[e] == '_' || text[e] == '.' ||
                                 ((text[e] == '-' || text[e] == '+') && (text[e - 1] == 'e' || text[e - 1] == 'E')))) {
        ++e;
      }
      t.text = text.substr(k, e - k);
      k = e;
    } else {
      t.text = std::string(1, ch);
      ++k;
    }
    tokens.push_back(t);
  }

  ConfigTable table;
  const std::string storage = Upper(prefix) + "_CONST";
  for (std::size_t k = 0; k < tokens.size();) {
    const Token& first = tokens[k];
    std::size_t end = k;
    while (end < tokens.size() && tokens[end].text != ";") ++end;
    if (end == tokens.size()) Fail(source, first.line, first.column, "", "found a declaration without ';'");
    std::vector<Token> st(tokens.begin() + static_cast<long>(k), tokens.begin() + static_cast<long>(end));
    k = end + 1;
    std::size_t p = 0;
    while (p < st.size() && (st[p].text == storage || st[p].text == "static" || st[p].text == "const" ||
                             st[p].text == "constexpr")) {
      ++p;
    }
    if (p + 3 > st.size() || (st[p].text != "double" && st[p].text != "int" && st[p].text != "char")) {
      Fail(source, first.line, first.column, "",
           "found '" + first.text + "', expected a constant '" + storage + " double|int|char " + prefix + "_<name> = ...;'");
    }
    const std::string type = st[p].text;
    const Token& name = st[p + 1];
    const auto it = by_header.find(name.text);
    if (it == by_header.end()) {
      Fail(source, name.line, name.column, name.text, "unknown constant, expected one of the " + prefix + "_* runtime keys");
    }
    const Field& f = *it->second;
    p += 2;
    bool array = false;
    if (p < st.size() && st[p].text == "[") {
      array = true;
      while (p < st.size() && st[p].text != "]") ++p;
      ++p;
    }
    if (p >= st.size() || st[p].text != "=") Fail(source, name.line, name.column, f.key, "expected '= value'");
    ++p;
    ConfigEntry e;
    e.line = p < st.size() ? st[p].line : name.line;
    e.column = p < st.size() ? st[p].column : name.column;
    const auto scalar = [&](const Token& t) {
      ConfigScalar v;
      v.line = t.line, v.column = t.column, v.text = t.text;
      if (t.string) {
        v.type = ConfigType::kString;
      } else if (macros.count(t.text)) {
        v.type = ConfigType::kInt;
        v.text = std::to_string(macros[t.text]);
      } else if (std::isalpha(static_cast<unsigned char>(t.text.front())) || t.text.front() == '_') {
        Fail(source, t.line, t.column, f.key, "found '" + t.text + "', expected a number or a defined " +
                                                  Upper(prefix) + "_* constant");
      } else {
        v.type = type == "double" ? ConfigType::kDouble : ConfigType::kInt;
      }
      return v;
    };
    if (array && type != "char") {
      if (p >= st.size() || st[p].text != "{") Fail(source, e.line, e.column, f.key, "expected '{' for an array");
      e.is_list = true;
      for (++p; p < st.size() && st[p].text != "}"; ++p) {
        if (st[p].text != ",") e.items.push_back(scalar(st[p]));
      }
    } else {
      if (p + 1 != st.size()) Fail(source, e.line, e.column, f.key, "expected one value before ';'");
      e.items.push_back(scalar(st[p]));
    }
    if (table.count(f.key)) Fail(source, name.line, name.column, f.key, "duplicate constant");
    table[f.key] = e;
  }
  return table;
}

// ---------------------------------------------------------------------------------------------
// Writers

std::string ValueText(const Field& f, bool json = false) {
  const auto list = [](const auto& v, auto fmt) {
    std::string s = "[";
    for (std::size_t k = 0; k < v.size(); ++k) s += (k ? ", " : "") + fmt(v[k]);
    return s + "]";
  };
  switch (f.kind) {
    case Kind::kText:
      return Quote(*f.s);
    case Kind::kDouble:
      return FormatRuntimeDouble(*f.d);
    case Kind::kInt:
      return std::to_string(*f.i);
    case Kind::kBool:
      return *f.i ? "true" : "false";
    case Kind::kEnum:
      for (const auto& [name, value] : f.spellings) {
        if (value == *f.i) return json ? Quote(name) : name;
      }
      return std::to_string(*f.i);
    case Kind::kDoubleList:
      return list(*f.dl, FormatRuntimeDouble);
    case Kind::kIntList:
      return list(*f.il, [](int x) { return std::to_string(x); });
  }
  return "";
}

bool IsIdentifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  return std::all_of(s.begin(), s.end(), [](char ch) { return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_'; });
}

// ROS names: optional leading '/', segments of identifiers (and, for ROS 2, `*` / `**`).
void CheckRosName(const std::string& name, const std::string& option, bool wildcards) {
  bool ok = !name.empty() && name.back() != '/';
  std::size_t start = !name.empty() && name[0] == '/' ? 1 : 0;
  while (ok && start <= name.size()) {
    std::size_t slash = name.find('/', start);
    if (slash == std::string::npos) slash = name.size();
    const std::string seg = name.substr(start, slash - start);
    ok = IsIdentifier(seg) || (wildcards && (seg == "*" || seg == "**"));
    start = slash + 1;
  }
  if (!ok) {
    throw std::invalid_argument(option + ": found '" + name + "', expected a ROS name: segments of letters, digits and _ "
                                "separated by '/', optionally absolute ('/name')" + (wildcards ? ", or /**" : ""));
  }
}

struct Prepared {
  RuntimeConfig config;
  Scratch scratch;
  std::vector<Field> fields;
};

std::unique_ptr<Prepared> Prepare(const RuntimeConfig& config, const WriteOptions& o) {
  config.Validate();
  auto p = std::make_unique<Prepared>();
  p->config = config;
  p->scratch.From(config);
  p->scratch.version = o.tool_version;
  p->scratch.source = o.source;
  p->fields = Fields(p->config, p->scratch);
  return p;
}

// How the runtime picks M (WindowForSpeed), stated in every file for whoever reads it.
constexpr const char* kWindowRule =
    "window rule: M = window_M of the window_speeds entry equal to the speed, else "
    "round(time_window * speed / point_spacing), half up; then clamped to [window_min, window_max]";

// The notes every file carries: the caller's, then the window rule.
std::vector<std::string> Notes(const WriteOptions& o) {
  std::vector<std::string> notes = o.notes;
  notes.emplace_back(kWindowRule);
  return notes;
}

std::string CommentBlock(const WriteOptions& o, const std::string& lead) {
  std::string s = lead + "Generated by omnitune " + o.tool_version + " export from " + Quote(o.source) +
                  " (omnitune-runtime/1). Units: SI.\n";
  for (const std::string& n : Notes(o)) s += lead + n + "\n";
  return s;
}

// Whether the YAML / JSON tree carries the field (empty optional tables are left out).
bool InTree(const Field& f) {
  if (f.header_only) return false;
  const bool empty = (f.kind == Kind::kDoubleList && f.dl->empty()) || (f.kind == Kind::kIntList && f.il->empty());
  return f.required || !empty;
}

// A dotted key as its mapping path and leaf ("pose.v.Kc": {pose, v}, Kc), and how many leading
// mappings it shares with `open` (those of the previous key).
struct TreeKey {
  std::vector<std::string> path;
  std::string leaf;
  std::size_t common = 0;
};

TreeKey Split(const std::string& key, const std::vector<std::string>& open) {
  TreeKey k;
  std::size_t start = 0;
  for (std::size_t dot; (dot = key.find('.', start)) != std::string::npos; start = dot + 1) {
    k.path.push_back(key.substr(start, dot - start));
  }
  k.leaf = key.substr(start);
  while (k.common < open.size() && k.common < k.path.size() && open[k.common] == k.path[k.common]) ++k.common;
  return k;
}

// The tree as block YAML, `base` spaces in.
std::string YamlTree(const Prepared& p, int base) {
  std::string s;
  std::vector<std::string> open;  // the mapping path of the previous line
  for (const Field& f : p.fields) {
    if (!InTree(f)) continue;
    const TreeKey k = Split(f.key, open);
    for (std::size_t d = k.common; d < k.path.size(); ++d) {
      s += std::string(static_cast<std::size_t>(base) + 2 * d, ' ') + k.path[d] + ":\n";
    }
    open = k.path;
    s += std::string(static_cast<std::size_t>(base) + 2 * k.path.size(), ' ') + k.leaf + ": " + ValueText(f) + "\n";
  }
  return s;
}

}  // namespace

std::string FormatRuntimeDouble(double x) {
  char buffer[64];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, x);
  std::string s(buffer, r.ptr);
  if (!std::isfinite(x)) return s;
  const std::size_t e = s.find_first_of("eE");
  const std::string mantissa = s.substr(0, e);
  if (mantissa.find('.') == std::string::npos) s.insert(e == std::string::npos ? s.size() : e, ".0");
  return s;
}

RuntimeConfig RuntimeConfigFromTable(const ConfigTable& table, const std::string& source) {
  RuntimeConfig c;
  Scratch s;
  s.From(c);
  const std::vector<Field> fields = Fields(c, s);
  const Getter get{source};
  std::set<std::string> known;
  for (const Field& f : fields) known.insert(f.key);
  for (const auto& [key, entry] : table) {
    const bool free_text = key.compare(0, 10, "generator.") == 0;  // tool, version, source, notes
    if (!known.count(key) && !free_text) {
      Fail(source, entry.line, entry.column, key, "unknown key, expected an omnitune-runtime/1 key (docs/control.md)");
    }
  }
  for (const Field& f : fields) {
    if (f.yaml_only) continue;
    const auto it = table.find(f.key);
    if (it == table.end()) {
      if (f.required) Fail(source, 0, 0, f.key, "missing");
      continue;
    }
    get.Read(it->second, f);
  }
  const auto at = [&](const std::string& key) -> const ConfigEntry* {
    const auto it = table.find(key);
    return it == table.end() ? nullptr : &it->second;
  };
  const auto fail_at = [&](const std::string& key, const std::string& what) {
    std::size_t index = 0;
    const bool indexed = key.find('[') != std::string::npos;
    const ConfigEntry* e = at(BaseKey(key, &index));
    if (e && indexed && index < e->items.size()) Fail(source, e->items[index].line, e->items[index].column, key, what);
    Fail(source, e ? e->line : 0, e ? e->column : 0, key, what);
  };
  if (s.format != kRuntimeFormat) fail_at("format", "found '" + s.format + "', expected " + kRuntimeFormat);
  if (s.speeds.size() != s.ms.size()) {
    fail_at("feedforward.window_M", "found " + std::to_string(s.ms.size()) + " values, expected one per entry of "
            "feedforward.window_speeds (" + std::to_string(s.speeds.size()) + ")");
  }
  const bool omni3 = c.robot.size() == 3 && std::equal(c.robot.wheel_angles_deg.begin(), c.robot.wheel_angles_deg.end(),
                                                      std::begin(kOmni3AnglesDeg));
  c.robot.kinematics = omni3 ? "omni3" : "omni";
  if (!c.robot.roller_angles_deg.empty()) {
    // A mecanum robot: its wheels at the corners (+-L, +-W) of a rectangle, in kMecanumCorners order.
    const auto& a = c.robot.wheel_angles_deg;
    const auto& l = c.robot.wheel_distance;
    if (a.size() != 4 || l.size() != 4 || c.robot.roller_angles_deg.size() != 4) {
      fail_at("robot.roller_angles_deg", "found a mecanum table with " + std::to_string(a.size()) +
                                             " wheels, expected 4 wheel angles, distances and roller angles");
    }
    const double half_length = l[0] * std::cos(a[0] * kDegree), half_width = l[0] * std::sin(a[0] * kDegree);
    for (std::size_t i = 0; i < 4; ++i) {
      const double x = l[i] * std::cos(a[i] * kDegree), y = l[i] * std::sin(a[i] * kDegree);
      const double tol = 1e-9 * (half_length + half_width);
      if (!(std::fabs(x - kMecanumCorners[i][0] * half_length) <= tol && std::fabs(y - kMecanumCorners[i][1] * half_width) <= tol)) {
        fail_at("robot.wheel_angles_deg[" + std::to_string(i) + "]",
                "the mecanum wheels (robot.roller_angles_deg given) must sit at (+-half_length, +-half_width) in the order "
                "front-left, front-right, rear-left, rear-right; wheel " + std::to_string(i + 1) + " does not");
      }
    }
    c.robot.kinematics = kMecanum;
    c.robot.half_length = half_length;
    c.robot.half_width = half_width;
  }
  c.feedforward.window_sizes.clear();
  for (std::size_t k = 0; k < s.speeds.size(); ++k) c.feedforward.window_sizes.push_back({s.speeds[k], s.ms[k]});
  const auto& specs = RuntimeSettingSpecs();
  for (std::size_t k = 0; k < specs.size(); ++k) {
    const SettingSpec::Type type = specs[k].type;
    if (type == SettingSpec::Type::kBool || type == SettingSpec::Type::kEnum) SetSetting(specs[k], c.settings, s.setting_ints[k]);
  }
  c.feedforward.mode = static_cast<FeedForwardMode>(s.mode);
  if (const auto p = c.Check()) fail_at(p->key, p->what);
  if (at("robot.num_wheels") && s.num_wheels != static_cast<int>(c.robot.wheel_angles_deg.size())) {
    fail_at("robot.num_wheels", "found " + std::to_string(s.num_wheels) + ", expected " +
                                    std::to_string(c.robot.wheel_angles_deg.size()) + " (the length of the wheel lists)");
  }
  // The derived gains must be what the model gives (they are written for firmware convenience).
  Scratch expected;
  expected.From(c);
  const auto& axes = kAxisNames;
  for (int a = 0; a < 3; ++a) {
    for (int g = 0; g < 2; ++g) {
      const std::string key = std::string("pose.") + axes[a] + (g ? ".ff_acceleration_gain" : ".ff_velocity_gain");
      if (at(key) && s.ff[a][g] != expected.ff[a][g]) {
        fail_at(key, "found " + FormatRuntimeDouble(s.ff[a][g]) + ", expected " + FormatRuntimeDouble(expected.ff[a][g]) +
                         (g ? " (tau / K of the axis)" : " (1 / K of the axis)"));
      }
    }
  }
  return c;
}

ConfigTable ParseRuntimeTable(const std::string& text, const std::string& source, const LoadOptions& options) {
  RuntimeFileFormat format = options.format;
  if (format == RuntimeFileFormat::kAuto) {
    const auto ends = [&](const char* ext) {
      const std::string e = ext;
      return source.size() >= e.size() && source.compare(source.size() - e.size(), e.size(), e) == 0;
    };
    const std::size_t first = text.find_first_not_of(" \t\r\n");
    if (ends(".h") || ends(".hpp") || ends(".hh")) {
      format = RuntimeFileFormat::kHeader;
    } else if (ends(".json") || (first != std::string::npos && text[first] == '{')) {
      format = RuntimeFileFormat::kJson;
    } else if (text.find("#ifndef") != std::string::npos || text.find("#define") != std::string::npos) {
      format = RuntimeFileFormat::kHeader;
    } else {
      format = RuntimeFileFormat::kYaml;
    }
  }
  switch (format) {
    case RuntimeFileFormat::kHeader:
      if (!IsIdentifier(options.header_prefix)) Fail(source, 0, 0, "header_prefix", "expected a C identifier");
      return ParseHeader(text, source, options.header_prefix);
    case RuntimeFileFormat::kJson:
      return JsonParser{text, source, {}, 0, {}}.Parse();
    default:
      return StripRoot(ParseYaml(text, source), source);
  }
}

RuntimeConfig ParseRuntimeConfig(const std::string& text, const std::string& source, const LoadOptions& options) {
  return RuntimeConfigFromTable(ParseRuntimeTable(text, source, options), source);
}

RuntimeConfig LoadRuntimeConfig(const std::string& path, const LoadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(path + ": cannot open the runtime configuration");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseRuntimeConfig(text.str(), path, options);
}

std::string WriteRuntimeRos2(const RuntimeConfig& config, const WriteOptions& o) {
  CheckRosName(o.ros2_node, "--node", true);
  const auto p = Prepare(config, o);
  return CommentBlock(o, "# ") + o.ros2_node + ":\n  ros__parameters:\n" + YamlTree(*p, 4);
}

std::string WriteRuntimeRos1(const RuntimeConfig& config, const WriteOptions& o) {
  if (!o.ros1_namespace.empty()) CheckRosName(o.ros1_namespace, "--namespace", false);
  const auto p = Prepare(config, o);
  if (o.ros1_namespace.empty()) return CommentBlock(o, "# ") + YamlTree(*p, 0);
  return CommentBlock(o, "# ") + o.ros1_namespace + ":\n" + YamlTree(*p, 2);
}

std::string WriteRuntimeJson(const RuntimeConfig& config, const WriteOptions& o) {
  const auto p = Prepare(config, o);
  std::string s = "{\n";
  std::vector<std::string> open;
  bool first_in_level = true;
  const auto close_to = [&](std::size_t depth) {
    while (open.size() > depth) {
      open.pop_back();
      s += "\n" + std::string(2 * (open.size() + 1), ' ') + "}";
    }
  };
  for (const Field& f : p->fields) {
    if (!InTree(f)) continue;
    const TreeKey k = Split(f.key, open);
    if (k.common < open.size()) {
      close_to(k.common);
      first_in_level = false;
    }
    for (std::size_t d = k.common; d < k.path.size(); ++d) {
      s += (first_in_level ? "" : ",\n") + std::string(2 * (d + 1), ' ') + Quote(k.path[d]) + ": {\n";
      open.push_back(k.path[d]);
      first_in_level = true;
    }
    const std::string indent(2 * (k.path.size() + 1), ' ');
    s += (first_in_level ? "" : ",\n") + indent + Quote(k.leaf) + ": " + ValueText(f, true);
    first_in_level = false;
    if (f.key == "generator.source") {
      std::string notes;
      for (const std::string& n : Notes(o)) notes += (notes.empty() ? "" : ", ") + Quote(n);
      s += ",\n" + indent + "\"notes\": [" + notes + "]";
    }
  }
  close_to(0);
  return s + "\n}\n";
}

std::string WriteRuntimeHeader(const RuntimeConfig& config, const WriteOptions& o) {
  const std::string& prefix = o.header_prefix;
  if (!IsIdentifier(prefix)) {
    throw std::invalid_argument("--prefix: found '" + prefix + "', expected a C identifier (letters, digits and _)");
  }
  const auto p = Prepare(config, o);
  const std::string up = Upper(prefix);
  const std::string guard = up + "_CONTROLLER_CONFIG_H_";
  const std::string k = up + "_CONST";
  std::string s = CommentBlock(o, "// ") + "// Do not edit: re-export instead.\n";
  s += "#ifndef " + guard + "\n#define " + guard + "\n\n";
  s += "#ifdef __cplusplus\n#define " + k + " static constexpr\n#else\n#define " + k + " static const\n#endif\n\n";
  for (const Field& f : p->fields) {
    if (f.yaml_only) continue;
    const std::string name = prefix + "_" + f.header;
    const std::string comment = "  // " + f.comment + "\n";
    switch (f.kind) {
      case Kind::kText:
        s += k + " char " + name + "[] = " + Quote(*f.s) + ";" + comment;
        break;
      case Kind::kDouble:
        s += k + " double " + name + " = " + FormatRuntimeDouble(*f.d) + ";" + comment;
        break;
      case Kind::kInt:
      case Kind::kBool:
        s += k + " int " + name + " = " + std::to_string(*f.i) + ";" + comment;
        break;
      case Kind::kEnum: {
        std::string current;
        for (const auto& [spelling, value] : f.spellings) {
          const std::string macro = Upper(name + "_" + spelling);
          s += "#define " + macro + " " + std::to_string(value) + "\n";
          if (value == *f.i) current = macro;
        }
        s += k + " int " + name + " = " + current + ";" + comment;
        break;
      }
      case Kind::kDoubleList:
      case Kind::kIntList: {
        const std::size_t n = f.kind == Kind::kIntList ? f.il->size() : f.dl->size();
        if (n == 0) break;  // C has no empty arrays; the reader takes a missing table as empty
        std::string list = ValueText(f);
        list = "{" + list.substr(1, list.size() - 2) + "}";
        s += k + (f.kind == Kind::kIntList ? " int " : " double ") + name + "[" + std::to_string(n) + "] = " + list + ";" +
             comment;
        break;
      }
    }
  }
  s += "\n#undef " + k + "\n\n#endif  // " + guard + "\n";
  return s;
}

}  // namespace omnitune::control

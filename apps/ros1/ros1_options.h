#pragma once
// The node's own options (private parameters beside the exported controller), each type-checked:
// a wrong type or an implausible value is an std::invalid_argument naming the parameter (exit 2).
// docs/control.md lists them with their defaults.
#include <xmlrpcpp/XmlRpcValue.h>

#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>
#include <string>

#include "omnitune/control/runtime_config.h"
#include "omnitune/control/supervisor.h"
#include "omnitune/trajectory/reference.h"

namespace omnitune::ros1 {

struct NodeOptions {
  std::string trajectory, trajectory_file;
  double speed = 1.0;          // m/s (speed scale at the nominal 1 m/s)
  bool on_odometry = false;    // ~trigger: odometry
  bool run_wheel_pi = false;
  std::string odom_frame = "odom";  // the frame of paths and references before any odometry arrives
  double path_rotation_radius = 0.25;  // m per rad of a turn on the spot in an unstamped path
  control::SupervisorLimits limits;
};

// `trajectory` is also the exported file's own section (trajectory.dt): a string there is the
// node's option (the older name of ~shape), a mapping the file's.
inline std::set<std::string> NodeOptionNames(XmlRpc::XmlRpcValue& all) {
  std::set<std::string> names = {
      "shape", "trajectory", "trajectory_file", "speed", "trigger", "run_wheel_pi", "odom_frame", "path_rotation_radius",
      "odometry_timeout", "max_linear_speed", "max_angular_speed", "max_linear_accel", "max_angular_accel",
      "max_wheel_speed", "extrapolate"};
  if (all.hasMember("trajectory") && all["trajectory"].getType() == XmlRpc::XmlRpcValue::TypeStruct) names.erase("trajectory");
  return names;
}

inline std::string DescribeXmlRpc(XmlRpc::XmlRpcValue& v) {
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeString: return "the string '" + static_cast<std::string>(v) + "'";
    case XmlRpc::XmlRpcValue::TypeBoolean: return static_cast<bool>(v) ? "true" : "false";
    case XmlRpc::XmlRpcValue::TypeInt: return std::to_string(static_cast<int>(v));
    case XmlRpc::XmlRpcValue::TypeDouble: {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.6g", static_cast<double>(v));
      return buf;
    }
    case XmlRpc::XmlRpcValue::TypeArray: return "a list";
    case XmlRpc::XmlRpcValue::TypeStruct: return "a mapping";
    default: return "a value of another type";
  }
}

// Reads the node's options from the private namespace's tree `all`; `ns` names them in messages.
inline NodeOptions ReadNodeOptions(XmlRpc::XmlRpcValue& all, const std::string& ns, const control::RuntimeConfig& config) {
  NodeOptions o;
  const auto bad = [&](const std::string& name, XmlRpc::XmlRpcValue& v, const std::string& expected) {
    return std::invalid_argument(ns + "/" + name + ": found " + DescribeXmlRpc(v) + ", expected " + expected);
  };
  const auto number = [&](const std::string& name, double* out, double lo, double hi, const std::string& unit) {
    if (!all.hasMember(name)) return false;
    XmlRpc::XmlRpcValue& v = all[name];
    double x = 0.0;
    if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble) {
      x = static_cast<double>(v);
    } else if (v.getType() == XmlRpc::XmlRpcValue::TypeInt) {
      x = static_cast<int>(v);
    } else {
      x = std::nan("");
    }
    char range[96];
    std::snprintf(range, sizeof range, "a number in (%g, %g] [%s]", lo, hi, unit.c_str());
    if (!(std::isfinite(x) && x > lo && x <= hi)) throw bad(name, v, range);
    *out = x;
    return true;
  };
  const auto flag = [&](const std::string& name, bool* out) {
    if (!all.hasMember(name)) return;
    XmlRpc::XmlRpcValue& v = all[name];
    if (v.getType() != XmlRpc::XmlRpcValue::TypeBoolean) throw bad(name, v, "true or false");
    *out = static_cast<bool>(v);
  };
  const auto text = [&](const std::string& name, std::string* out) {
    if (!all.hasMember(name)) return;
    XmlRpc::XmlRpcValue& v = all[name];
    if (v.getType() != XmlRpc::XmlRpcValue::TypeString) throw bad(name, v, "a string");
    *out = static_cast<std::string>(v);
  };

  // Plausible periods: a pose loop between 1 kHz and 1 Hz, a wheel loop between 10 kHz and 10 Hz.
  if (!(config.pose.period >= 1e-3 && config.pose.period <= 1.0)) {
    throw std::invalid_argument(ns + "/pose/period: found " + std::to_string(config.pose.period) +
                                " s, expected a pose period in [0.001, 1] s for the node");
  }
  if (!(config.wheel_pi.period >= 1e-4 && config.wheel_pi.period <= 0.1)) {
    throw std::invalid_argument(ns + "/wheel_pi/period: found " + std::to_string(config.wheel_pi.period) +
                                " s, expected a wheel period in [0.0001, 0.1] s for the node");
  }

  (void)number("speed", &o.speed, 0.0, 10.0, "m/s");
  o.limits = control::DefaultSupervisorLimits(config, o.speed);
  std::string trigger = "timer";
  text("trigger", &trigger);
  if (trigger != "timer" && trigger != "odometry") {
    XmlRpc::XmlRpcValue& v = all["trigger"];
    throw bad("trigger", v, "timer or odometry");
  }
  o.on_odometry = trigger == "odometry";
  flag("run_wheel_pi", &o.run_wheel_pi);
  flag("extrapolate", &o.limits.extrapolate);
  std::string shape_key = "shape";
  text("shape", &o.trajectory);
  if (o.trajectory.empty() && all.hasMember("trajectory") &&
      all["trajectory"].getType() != XmlRpc::XmlRpcValue::TypeStruct) {
    shape_key = "trajectory";
    text("trajectory", &o.trajectory);
  }
  if (!o.trajectory.empty()) {
    try {
      (void)trajectory::ParseReferenceShape(o.trajectory);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(ns + "/" + shape_key + ": " + e.what());
    }
  }
  text("trajectory_file", &o.trajectory_file);
  text("odom_frame", &o.odom_frame);
  (void)number("path_rotation_radius", &o.path_rotation_radius, 0.0, 100.0, "m/rad");
  (void)number("odometry_timeout", &o.limits.odometry_timeout, 0.0, 10.0, "s");
  (void)number("max_linear_speed", &o.limits.max_linear_speed, 0.0, 100.0, "m/s");
  (void)number("max_angular_speed", &o.limits.max_angular_speed, 0.0, 100.0, "rad/s");
  (void)number("max_linear_accel", &o.limits.max_linear_accel, 0.0, 1000.0, "m/s^2");
  (void)number("max_angular_accel", &o.limits.max_angular_accel, 0.0, 1000.0, "rad/s^2");
  double wheel = 0.0;
  // The robot's wheel limit and the controller's (K v_max): the tighter wins.
  if (number("max_wheel_speed", &wheel, 0.0, 1e4, "rad/s")) o.limits.max_wheel_speed = std::min(o.limits.max_wheel_speed, wheel);
  try {
    o.limits.Validate(config.pose.period);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(ns + "/" + e.what());
  }
  return o;
}

}  // namespace omnitune::ros1

// ROS 1 on a real roscore: the ROS 1 export through `rosparam load` / `rosparam get`, and the
// closed loop over topics (this test process is the robot: the Bullet plant and the firmware's
// wheel PIs; omnitune_ros1_node is the controller) against the in-process `validate` run.
//
// Everything runs on 127.0.0.1 (ROS_MASTER_URI=http://127.0.0.1:<free port>, ROS_IP=127.0.0.1);
// roscore and the node are started and stopped by the test, every wait is bounded.
#pragma GCC diagnostic ignored "-Wnull-dereference"  // GCC 12 false positive in <streambuf>, see export_cli_test
#include <arpa/inet.h>
#include <fcntl.h>
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <netinet/in.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <signal.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Float64MultiArray.h>
#include <std_msgs/String.h>
#include <std_srvs/Trigger.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <map>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <thread>

#include "omnitune/control/runtime_file.h"
#include "omnitune/ident/bag_reader.h"
#include "omnitune/ident/csv.h"
#include "omnitune/plant/plant.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/trajectory/reference.h"
#include "omnitune/evaluation/validation.h"
#include "ros1_params.h"
#include "testing/test_util.h"
#include "tuning/paper_controller.h"

// A message of any type, already serialized: how the test publishes custom message types that
// have no generated C++ code (the bag stores their definitions, which is what the reader uses).
struct RawMessage {
  std::vector<std::uint8_t> bytes;
  static inline std::string type, md5, definition;
};

namespace ros {
namespace message_traits {
template <>
struct MD5Sum<RawMessage> {
  static const char* value() { return RawMessage::md5.c_str(); }
  static const char* value(const RawMessage&) { return value(); }
};
template <>
struct DataType<RawMessage> {
  static const char* value() { return RawMessage::type.c_str(); }
  static const char* value(const RawMessage&) { return value(); }
};
template <>
struct Definition<RawMessage> {
  static const char* value() { return RawMessage::definition.c_str(); }
  static const char* value(const RawMessage&) { return value(); }
};
}  // namespace message_traits
namespace serialization {
template <>
struct Serializer<RawMessage> {
  template <typename Stream>
  static void write(Stream& stream, const RawMessage& m) {
    std::memcpy(stream.advance(static_cast<std::uint32_t>(m.bytes.size())), m.bytes.data(), m.bytes.size());
  }
  static std::uint32_t serializedLength(const RawMessage& m) { return static_cast<std::uint32_t>(m.bytes.size()); }
};
}  // namespace serialization
}  // namespace ros

namespace omnitune::testing {
namespace {

constexpr double kStartupTimeout = 30.0;  // s, roscore and node start-up
constexpr double kTickTimeout = 5.0;      // s, one pose tick round trip

int FreePort() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  if (::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    ::close(s);
    return 0;
  }
  ::close(s);
  return ntohs(a.sin_port);
}

// Starts argv in its own process group, stdout and stderr to `log`.
pid_t Spawn(const std::vector<std::string>& argv, const std::string& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setpgid(0, 0);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execvp(args[0], args.data());
    ::_exit(127);
  }
  if (pid > 0) ::setpgid(pid, pid);
  return pid;
}

// Waits up to `seconds` for pid; returns its exit status, or -1 if it is still running.
int WaitFor(pid_t pid, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  for (;;) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (std::chrono::steady_clock::now() > end) return -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

void Stop(pid_t pid) {
  if (pid <= 0) return;
  ::kill(-pid, SIGINT);
  if (WaitFor(pid, 10.0) >= 0) return;
  ::kill(-pid, SIGKILL);
  (void)WaitFor(pid, 5.0);
}

std::string Capture(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  ::pclose(p);
  return out;
}

bool Has(const std::string& text, const std::string& what) { return text.find(what) != std::string::npos; }

// omnitune_ros1_node with the given arguments, stopped when it goes out of scope.
struct Node {
  pid_t pid;
  Node(std::vector<std::string> args, const std::string& log) {
    args.insert(args.begin(), std::string(OMNITUNE_BIN_DIR) + "/omnitune_ros1_node");
    pid = Spawn(args, log);
  }
  ~Node() { Stop(pid); }
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;
};

// Runs this process's ROS callbacks until `done` or `seconds` have passed; false on time-out.
bool SpinUntil(const std::function<bool()>& done, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    ros::getGlobalCallbackQueue()->callAvailable(ros::WallDuration(0.001));
  }
  return true;
}

class Ros1 : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (std::system("command -v roscore >/dev/null 2>&1 && command -v rosparam >/dev/null 2>&1") != 0) {
      skip_ = "ROS 1 is not installed (roscore, rosparam: Debian ros-core); scripts/setup installs it";
      return;
    }
    home_ = new TempDir();
    const int port = FreePort();
    ASSERT_GT(port, 0);
    const std::string uri = "http://127.0.0.1:" + std::to_string(port);
    ::setenv("ROS_MASTER_URI", uri.c_str(), 1);
    ::setenv("ROS_IP", "127.0.0.1", 1);
    ::unsetenv("ROS_HOSTNAME");
    ::setenv("ROS_HOME", home_->path().c_str(), 1);
    ::setenv("ROS_LOG_DIR", (*home_ / "log").c_str(), 1);
    roscore_ = Spawn({"roscore", "-p", std::to_string(port)}, *home_ / "roscore.log");
    ASSERT_GT(roscore_, 0);
    ros::M_string remap;
    ros::init(remap, "omnitune_test_robot", ros::init_options::NoSigintHandler | ros::init_options::NoRosout);
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(kStartupTimeout);
    while (!ros::master::check()) {
      ASSERT_LT(std::chrono::steady_clock::now(), end) << "roscore did not come up: " << ReadFile(*home_ / "roscore.log");
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ros::start();
  }

  static void TearDownTestSuite() {
    if (ros::isStarted()) ros::shutdown();
    Stop(roscore_);
    delete home_;
  }

  void SetUp() override {
    if (!skip_.empty()) GTEST_SKIP() << skip_;
    const CliResult r = TunePaperController(dir, controller);
    ASSERT_EQ(r.code, 0) << r.err;
  }

  std::string ExportRos1(const std::string& ns) {
    const std::string file = dir / (ns + ".yaml");
    const CliResult r = RunCli("export --controller '" + controller + "' --format ros1 --namespace " + ns + " -o '" + file + "'");
    EXPECT_EQ(r.code, 0) << r.err;
    // A node's private options given on its command line (`_trigger:=odometry`) stay on the
    // parameter server after it exits: cleared, so each test's node has only what it is given.
    (void)std::system(("rosparam delete /" + ns + " >/dev/null 2>&1").c_str());
    EXPECT_EQ(std::system(("rosparam load '" + file + "'").c_str()), 0);
    return file;
  }

  static inline std::string skip_;
  static inline TempDir* home_ = nullptr;
  static inline pid_t roscore_ = 0;
  TempDir dir;
  std::string controller = dir / "controller.yaml";
};

TEST_F(Ros1, ExportSurvivesRosparamLoadAndGetWithEveryTypeIntact) {
  WriteFile(controller, Replace(Replace(ReadFile(controller), "L: 0.0,", "L: 5.0e-05,"), "anti_windup: conditional",
                                "anti_windup: back_calculation"));
  const std::string file = ExportRos1("typed");
  const control::ConfigTable exported = control::ParseRuntimeTable(ReadFile(file), file);
  XmlRpc::XmlRpcValue tree;
  ASSERT_TRUE(ros::param::get("/typed", tree));
  control::ConfigTable served;
  ros1::Flatten(tree, "", &served);
  ASSERT_EQ(served.size(), exported.size());
  int doubles = 0;
  for (const auto& [key, e] : exported) {
    ASSERT_TRUE(served.count(key)) << key;
    const control::ConfigEntry& s = served.at(key);
    ASSERT_EQ(s.is_list, e.is_list) << key;
    ASSERT_EQ(s.items.size(), e.items.size()) << key;
    for (std::size_t i = 0; i < e.items.size(); ++i) {
      const control::ConfigScalar& x = e.items[i];
      control::ConfigType expected = control::ConfigType::kString;
      if (x.type == control::ConfigType::kUntyped) {
        if (x.text == "true" || x.text == "false") {
          expected = control::ConfigType::kBool;
        } else if (x.text.find_first_not_of("-0123456789") == std::string::npos) {
          expected = control::ConfigType::kInt;
        } else if (x.text.find_first_not_of("-+.0123456789e") == std::string::npos) {
          expected = control::ConfigType::kDouble;
        }
      }
      EXPECT_EQ(static_cast<int>(s.items[i].type), static_cast<int>(expected)) << key << " = " << x.text;
      if (expected == control::ConfigType::kDouble) {
        ++doubles;
        EXPECT_EQ(std::stod(s.items[i].text), std::stod(x.text)) << key;  // the exact double
      }
    }
  }
  EXPECT_GT(doubles, 40);
  // The whole configuration from the parameter server equals the file's, bit for bit.
  EXPECT_EQ(control::WriteRuntimeJson(control::RuntimeConfigFromTable(served, "/typed")),
            control::WriteRuntimeJson(control::LoadRuntimeConfig(file)));
  // rosparam get prints a float, not the string '5e-05' YAML 1.1 made of the old export.
  const std::string got = Capture("rosparam get /typed/wheel_pi/L");
  EXPECT_EQ(std::stod(got), 5e-05) << got;
  EXPECT_FALSE(Has(got, "'")) << got;
  double L = 0.0;
  EXPECT_TRUE(ros::param::get("/typed/wheel_pi/L", L));
  EXPECT_EQ(L, 5e-05);
  // What the old export wrote does become a string, and the node's mapping says so.
  ASSERT_EQ(std::system("rosparam set /typed/wheel_pi/L 5e-05"), 0);
  ASSERT_TRUE(ros::param::get("/typed", tree));
  served.clear();
  ros1::Flatten(tree, "", &served);
  try {
    (void)control::RuntimeConfigFromTable(served, "/typed");
    ADD_FAILURE() << "a string L was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "/typed: wheel_pi.L: found the string '5e-05', expected a finite number");
  }
}

TEST_F(Ros1, NodeRefusesBadParametersWithExitCode2) {
  const std::string bin = std::string(OMNITUNE_BIN_DIR) + "/omnitune_ros1_node";
  const pid_t empty = Spawn({bin, "__name:=nothing_loaded"}, dir / "empty.log");
  EXPECT_EQ(WaitFor(empty, kStartupTimeout), 2);
  EXPECT_TRUE(Has(ReadFile(dir / "empty.log"), "parameters under /nothing_loaded: missing")) << ReadFile(dir / "empty.log");
  ExportRos1("badnode");
  ASSERT_EQ(std::system("rosparam set /badnode/feedforward/window_M '[5, 8, 100]'"), 0);
  const pid_t bad = Spawn({bin, "__name:=badnode"}, dir / "bad.log");
  EXPECT_EQ(WaitFor(bad, kStartupTimeout), 2);
  EXPECT_TRUE(Has(ReadFile(dir / "bad.log"), "feedforward.window_M[2]: found 100, expected an integer in [3, 64]"))
      << ReadFile(dir / "bad.log");
}

// The robot side of the closed loop, as RunValidation does it in process: per 10 ms the encoder
// speeds, the firmware's wheel PIs and a Bullet step; per pose period one odometry message out
// and the controller's wheel-speed references back (lock-step: the next step waits for them).
TEST_F(Ros1, ClosedLoopOverTopicsMatchesValidate) {
  ExportRos1("omni_controller");
  const tuning::ControllerConfig config = tuning::ReadControllerConfig(controller);
  const plant::RobotDescription robot = plant::Default5dpoRobot();
  const trajectory::ReferenceShape shape = trajectory::ReferenceShape::kSquareVaryingHeading;
  const double speed = 0.75;

  const Node node({"__name:=omni_controller", "_trajectory:=square-th", "_speed:=0.75", "_trigger:=odometry"},
                  dir / "node.log");
  ASSERT_GT(node.pid, 0);

  ros::NodeHandle nh;
  ros::Publisher odom_pub = nh.advertise<nav_msgs::Odometry>("odom", 10);
  std::vector<double> refs;
  int refs_count = 0;
  geometry_msgs::PoseStamped reference;
  ros::Subscriber refs_sub = nh.subscribe<std_msgs::Float64MultiArray>(
      "wheel_speed_refs", 10, [&](const std_msgs::Float64MultiArray::ConstPtr& m) { refs = m->data, ++refs_count; },
      ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
  ros::Subscriber ref_sub = nh.subscribe<geometry_msgs::PoseStamped>(
      "reference", 10, [&](const geometry_msgs::PoseStamped::ConstPtr& m) { reference = *m; }, ros::VoidConstPtr(),
      ros::TransportHints().tcpNoDelay());
  ASSERT_TRUE(SpinUntil([&] { return odom_pub.getNumSubscribers() > 0 && refs_sub.getNumPublishers() > 0 &&
                                      ref_sub.getNumPublishers() > 0; },
                         kStartupTimeout))
      << ReadFile(dir / "node.log");

  const control::WheelPiParams pi_params = evaluation::WheelPiParamsFrom(config);
  const int n = static_cast<int>(robot.wheels.size());
  std::vector<control::WheelPi> pis(static_cast<std::size_t>(n), control::WheelPi(pi_params));
  const double h = pi_params.period;
  const int ticks_per_pose = static_cast<int>(std::lround(config.pose.period / h));
  control::Trajectory trajectory;
  trajectory.poses = trajectory::GenerateReferenceTrajectory(shape);
  const double t_end = trajectory.Duration(speed) + 3.0 * config.pose.period;
  std::unique_ptr<plant::Plant> sim = plant::MakeBulletPlant(robot, 1);
  sim->Reset({trajectory.poses.front().x, trajectory.poses.front().y, trajectory.poses.front().theta});
  const double rad_per_tick = 2.0 * 3.14159265358979323846 / robot.TicksPerWheelRev();
  std::vector<std::int64_t> last(static_cast<std::size_t>(n), 0);
  control::WheelVector voltages = control::WheelVector::Zero(n);
  std::vector<control::Pose> robot_poses, reference_poses;
  bool completed = false;
  const ros::Time base(100.0);
  for (long k = 0;; ++k) {
    const double t = static_cast<double>(k) * h;
    const plant::PlantState& s = sim->state();
    control::WheelVector measured(n);
    for (int i = 0; i < n; ++i) {
      const auto ticks = s.encoder_ticks[static_cast<std::size_t>(i)];
      measured[i] = static_cast<double>(ticks - last[static_cast<std::size_t>(i)]) * rad_per_tick / h;
      last[static_cast<std::size_t>(i)] = ticks;
    }
    if (k % ticks_per_pose == 0) {
      if (t > t_end) break;
      nav_msgs::Odometry odom;
      odom.header.stamp = base + ros::Duration(t);
      odom.header.frame_id = "odom";
      odom.pose.pose.position.x = s.pose_W.x;
      odom.pose.pose.position.y = s.pose_W.y;
      odom.pose.pose.orientation.z = std::sin(s.pose_W.theta / 2.0);
      odom.pose.pose.orientation.w = std::cos(s.pose_W.theta / 2.0);
      const int before = refs_count;
      odom_pub.publish(odom);
      ASSERT_TRUE(SpinUntil([&] { return refs_count > before && reference.header.stamp == odom.header.stamp; },
                             kTickTimeout))
          << "no reply to the odometry at t = " << t << "\n" << ReadFile(dir / "node.log");
      ASSERT_EQ(refs.size(), static_cast<std::size_t>(n));
      robot_poses.push_back({s.pose_W.x, s.pose_W.y, s.pose_W.theta});
      const auto& q = reference.pose.orientation;
      reference_poses.push_back({reference.pose.position.x, reference.pose.position.y, 2.0 * std::atan2(q.z, q.w)});
      if (reference.pose.position.z == 1.0) {
        completed = true;
        break;
      }
    }
    for (int i = 0; i < n; ++i) {
      voltages[i] = pis[static_cast<std::size_t>(i)].Update(refs[static_cast<std::size_t>(i)], measured[i]).voltage;
    }
    sim->Step(voltages, h);
  }
  EXPECT_TRUE(completed);
  const evaluation::TrackingMetrics over_ros =
      evaluation::ComputeTrackingMetrics(robot_poses, reference_poses, reference_poses, evaluation::TrackingTolerances{});

  evaluation::ValidationCase run;
  run.shape = shape;
  run.speed = speed;
  evaluation::ValidationOptions options;
  options.seed = 1;
  const evaluation::ValidationResult in_process = evaluation::RunValidation(config, robot, run, options);
  ASSERT_TRUE(in_process.completed);
  // Tolerance: the two runs differ only by the heading's trip through a quaternion (odometry in,
  // reference out): a few 1e-16 rad, which a stable loop does not amplify. 1e-6 m / 1e-6 deg is
  // ten orders above that and far below anything a tuning decision would notice (mm, 0.1 deg).
  constexpr double kMetres = 1e-6, kDegrees = 1e-6, kEh = 1e-6;
  EXPECT_NEAR(over_ros.e_d_avg, in_process.metrics.e_d_avg, kMetres);
  EXPECT_NEAR(over_ros.e_d_max, in_process.metrics.e_d_max, kMetres);
  EXPECT_NEAR(over_ros.e_t_avg, in_process.metrics.e_t_avg, kMetres);
  EXPECT_NEAR(over_ros.e_theta_avg_deg, in_process.metrics.e_theta_avg_deg, kDegrees);
  EXPECT_NEAR(over_ros.e_theta_max_deg, in_process.metrics.e_theta_max_deg, kDegrees);
  EXPECT_NEAR(over_ros.e_h, in_process.metrics.e_h, kEh);
  EXPECT_EQ(robot_poses.size(), static_cast<std::size_t>(in_process.metrics.samples));
  RecordProperty("e_d_avg_ros", std::to_string(over_ros.e_d_avg));
  std::printf("over ROS: e_d_avg %.9g m, e_theta_avg %.9g deg, e_h %.9g; in process: %.9g m, %.9g deg, %.9g (%zu ticks)\n",
              over_ros.e_d_avg, over_ros.e_theta_avg_deg, over_ros.e_h, in_process.metrics.e_d_avg,
              in_process.metrics.e_theta_avg_deg, in_process.metrics.e_h, robot_poses.size());
}


// A trajectory from a nav_msgs/Path, and the wheel PIs in the node (wheel speeds in, voltages out).
TEST_F(Ros1, NodeFollowsAPathMessageAndRunsTheWheelPis) {
  ExportRos1("pathnode");
  const Node node({"__name:=pathnode", "_trigger:=odometry", "_run_wheel_pi:=true", "_odometry_timeout:=5.0"}, dir / "path.log");
  ASSERT_GT(node.pid, 0);
  ros::NodeHandle nh;
  ros::Publisher path_pub = nh.advertise<nav_msgs::Path>("path", 1);
  ros::Publisher odom_pub = nh.advertise<nav_msgs::Odometry>("odom", 10);
  ros::Publisher speeds_pub = nh.advertise<std_msgs::Float64MultiArray>("wheel_speeds", 10);
  std::vector<double> refs, volts;
  geometry_msgs::PoseStamped reference;
  ros::Subscriber refs_sub = nh.subscribe<std_msgs::Float64MultiArray>(
      "wheel_speed_refs", 10, [&](const std_msgs::Float64MultiArray::ConstPtr& m) { refs = m->data; });
  ros::Subscriber volts_sub = nh.subscribe<std_msgs::Float64MultiArray>(
      "wheel_voltages", 10, [&](const std_msgs::Float64MultiArray::ConstPtr& m) { volts = m->data; });
  ros::Subscriber ref_sub = nh.subscribe<geometry_msgs::PoseStamped>(
      "reference", 10, [&](const geometry_msgs::PoseStamped::ConstPtr& m) { reference = *m; });
  ASSERT_TRUE(SpinUntil([&] { return path_pub.getNumSubscribers() > 0 && odom_pub.getNumSubscribers() > 0 &&
                                      speeds_pub.getNumSubscribers() > 0 && refs_sub.getNumPublishers() > 0 &&
                                      volts_sub.getNumPublishers() > 0 && ref_sub.getNumPublishers() > 0; },
                         kStartupTimeout))
      << ReadFile(dir / "path.log");
  nav_msgs::Path path;
  for (int k = 0; k < 50; ++k) {
    geometry_msgs::PoseStamped p;
    p.pose.position.x = 1.0 + 0.04 * k;
    p.pose.orientation.w = 1.0;
    path.poses.push_back(p);
  }
  path_pub.publish(path);
  // Odometry at the path's start until the node plays the path (its reference leaves the origin).
  nav_msgs::Odometry odom;
  odom.pose.pose.position.x = 1.0;
  odom.pose.pose.orientation.w = 1.0;
  int k = 0;
  ASSERT_TRUE(SpinUntil([&] {
    if (reference.pose.position.x > 0.5) return true;
    odom.header.stamp = ros::Time(100.0 + 0.04 * k++);
    odom_pub.publish(odom);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    return false;
  }, kTickTimeout)) << ReadFile(dir / "path.log");
  ASSERT_TRUE(SpinUntil([&] { return refs.size() == 3; }, kTickTimeout));
  // Let the odometry still in flight be answered: the node's references are then the last ones seen
  // (the watchdog, 5 s here, does not zero them meanwhile).
  (void)SpinUntil([] { return false; }, 0.3);
  ASSERT_GT(std::abs(refs[0]) + std::abs(refs[1]), 1.0);  // moving along the line: wheel speeds
  const std::vector<double> sent_refs = refs;
  std_msgs::Float64MultiArray speeds;
  speeds.data = {0.5, -0.25, 0.0};
  speeds_pub.publish(speeds);
  ASSERT_TRUE(SpinUntil([&] { return volts.size() == 3; }, kTickTimeout)) << ReadFile(dir / "path.log");
  const tuning::ControllerConfig config = tuning::ReadControllerConfig(controller);
  for (std::size_t i = 0; i < 3; ++i) {
    control::WheelPi pi(evaluation::WheelPiParamsFrom(config));
    EXPECT_EQ(volts[i], pi.Update(sent_refs[i], speeds.data[i]).voltage) << i;
  }
}

// The default trigger: a tick every pose.period of ROS time on the latest odometry (extrapolated
// to the tick), here with a trajectory from a file.
TEST_F(Ros1, TimerTriggerTicksOnItsOwnWithATrajectoryFile) {
  ExportRos1("timernode");
  std::string line = "# x y theta\n";
  for (int k = 0; k < 100; ++k) line += std::to_string(2.0 + 0.04 * k) + ", 0.0, 0.0\n";
  WriteFile(dir / "line.txt", line);
  const Node node({"__name:=timernode", "_trajectory_file:=" + dir / "line.txt"}, dir / "timer.log");
  ros::NodeHandle nh;
  ros::Publisher odom_pub = nh.advertise<nav_msgs::Odometry>("odom", 10);
  int ticks = 0;
  geometry_msgs::PoseStamped reference;
  ros::Subscriber ref_sub = nh.subscribe<geometry_msgs::PoseStamped>(
      "reference", 10, [&](const geometry_msgs::PoseStamped::ConstPtr& m) { reference = *m, ++ticks; });
  ASSERT_TRUE(SpinUntil([&] { return odom_pub.getNumSubscribers() > 0 && ref_sub.getNumPublishers() > 0; },
                        kStartupTimeout))
      << ReadFile(dir / "timer.log");
  nav_msgs::Odometry odom;
  odom.pose.pose.position.x = 2.0;
  odom.pose.pose.orientation.w = 1.0;
  auto next = std::chrono::steady_clock::now();
  ASSERT_TRUE(SpinUntil([&] {
    if (std::chrono::steady_clock::now() >= next) {  // odometry at 25 Hz, not in step with the node
      odom.header.stamp = ros::Time::now();
      odom_pub.publish(odom);
      next += std::chrono::milliseconds(40);
    }
    return ticks >= 5;
  }, kTickTimeout)) << ReadFile(dir / "timer.log");
  EXPECT_GE(reference.pose.position.x, 2.0);  // the file's trajectory
  EXPECT_LE(reference.pose.position.x, 6.0);
}

// ---- The node on a robot that is not ours: faults and timing --------------------------------
// tests/ros1/test_robot.py: rospy, a first-order body lag of 0.1 s, odometry at 25 Hz, nothing of
// omnitune's. It logs every cmd_vel and odometry (wall time) for the checks below.

struct RobotLog {
  struct Command {
    double t, v, vn, w;
  };
  std::vector<Command> commands;
  std::vector<double> odometry;  // send times
  std::vector<std::pair<double, double>> reference_stamps;  // arrival, the node's tick time [s]
  std::vector<std::pair<double, std::string>> states;
};

RobotLog ReadRobotLog(const std::string& path) {
  RobotLog log;
  std::istringstream in(ReadFile(path));
  std::string line;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded()) continue;
    if (j.contains("cmd")) log.commands.push_back({j["t"], j["cmd"][0], j["cmd"][1], j["cmd"][2]});
    if (j.contains("odom")) log.odometry.push_back(j["t"]);
    if (j.contains("state")) log.states.emplace_back(j["t"], j["state"]);
    if (j.contains("reference_stamp")) log.reference_stamps.emplace_back(j["t"], j["reference_stamp"]);
  }
  return log;
}

bool Moving(const RobotLog::Command& c) { return c.v != 0.0 || c.vn != 0.0 || c.w != 0.0; }

// The independent robot at the start of the square, with its own options.
pid_t StartRobot(const std::string& out, std::vector<std::string> args) {
    const control::Pose start = trajectory::GenerateReferenceTrajectory(trajectory::ReferenceShape::kSquare).front();
    std::vector<std::string> argv = {"/usr/bin/python3", SourceDir() + "/tests/ros1/test_robot.py", "--out", out,
                                     "--x", std::to_string(start.x), "--y", std::to_string(start.y),
                                     "--theta", std::to_string(start.theta)};
    argv.insert(argv.end(), args.begin(), args.end());
    return Spawn(argv, out + ".stderr");
  }
// Waits until the robot's log shows a moving command (the run has started); false on time-out.
bool WaitForMotion(const std::string& out) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(kStartupTimeout);
    while (std::chrono::steady_clock::now() < end) {
      const RobotLog log = ReadRobotLog(out);
      if (std::any_of(log.commands.begin(), log.commands.end(), Moving)) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }
bool HavePython() {
  return std::system("/usr/bin/python3 -c 'import rospy, nav_msgs.msg, geometry_msgs.msg' >/dev/null 2>&1") == 0;
}

// Odometry stops 4 s into the square at 0.5 m/s: within the timeout the command is zero and stays
// zero, and nothing before is above the limits (default 1.5 x 0.5 + 0.25 = 1 m/s).
TEST_F(Ros1, OdometryThatStopsMidRunStopsTheRobot) {
  if (!HavePython()) GTEST_SKIP() << "python3-rospy / python3-nav-msgs missing (scripts/setup installs them)";
  // Both triggers: the timer's ticks see the stale odometry; the odometry trigger has no tick
  // without odometry, and its wall-clock watchdog must stop the robot.
  for (const std::string trigger : {"timer", "odometry"}) {
    SCOPED_TRACE(trigger);
    ExportRos1("omni_controller");
    const Node node({"__name:=omni_controller", "_shape:=square", "_speed:=0.5", "_trigger:=" + trigger}, dir / "node.log");
    const std::string out = dir / ("robot_" + trigger + ".jsonl");
    const pid_t robot = StartRobot(out, {"--stop-after", "4", "--duration", "12"});
    ASSERT_TRUE(WaitForMotion(out)) << ReadFile(dir / "node.log") << ReadFile(out + ".stderr");
    ASSERT_GE(WaitFor(robot, 30.0), 0) << "the test robot did not finish";
    const RobotLog log = ReadRobotLog(out);
    ASSERT_FALSE(log.odometry.empty());
    const double last_odometry = log.odometry.back();
    int zero_after = 0, moving_before = 0;
    double fastest = 0.0;
    for (const auto& c : log.commands) {
      fastest = std::max(fastest, std::hypot(c.v, c.vn));
      if (c.t > last_odometry + 0.5) {
        EXPECT_FALSE(Moving(c)) << "a moving command " << c.t - last_odometry << " s after the last odometry";
        ++zero_after;
      } else if (Moving(c)) {
        ++moving_before;
      }
    }
    EXPECT_GT(moving_before, 50);
    EXPECT_GT(zero_after, 0);  // the node keeps commanding zero while it holds
    EXPECT_LE(fastest, 1.0 + 1e-9);
    EXPECT_TRUE(std::any_of(log.states.begin(), log.states.end(), [](const auto& s) { return s.second == "holding"; }));
    std::printf("trigger %s: odometry stopped at %.2f s; fastest command %.3f m/s; %d zero commands after\n",
                trigger.c_str(), last_odometry, fastest, zero_after);
  }
}

// SIGINT (and SIGTERM) mid-run: the node exits 0 and the last cmd_vel the robot got is zero.
TEST_F(Ros1, SigintMidRunLeavesAZeroCommand) {
  if (!HavePython()) GTEST_SKIP() << "python3-rospy / python3-nav-msgs missing (scripts/setup installs them)";
  ExportRos1("omni_controller");
  for (const int sig : {SIGINT, SIGTERM}) {
    const std::string out = dir / ("robot" + std::to_string(sig) + ".jsonl");
    const pid_t node = Spawn({std::string(OMNITUNE_BIN_DIR) + "/omnitune_ros1_node", "__name:=omni_controller",
                              "_shape:=square", "_speed:=0.5"},
                             dir / "node.log");
    const pid_t robot = StartRobot(out, {"--duration", "30"});
    ASSERT_TRUE(WaitForMotion(out)) << ReadFile(dir / "node.log");
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    ::kill(node, sig);
    const int code = WaitFor(node, 10.0);
    EXPECT_EQ(code, 0) << ReadFile(dir / "node.log");
    if (code < 0) Stop(node);  // still running: stopped by force (WaitFor has reaped it otherwise)
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    Stop(robot);
    const RobotLog log = ReadRobotLog(out);
    ASSERT_FALSE(log.commands.empty());
    EXPECT_FALSE(Moving(log.commands.back())) << "last cmd_vel " << log.commands.back().v << ", " << log.commands.back().vn;
  }
}

// Odometry 1 ms before the node's tick (with the robot's own timing jitter) against 20 ms before:
// the command's jumps between ticks stay within twice those of the good phase.
TEST_F(Ros1, OdometryJustBeforeTheTickDoesNotShakeTheCommand) {
  if (!HavePython()) GTEST_SKIP() << "python3-rospy / python3-nav-msgs missing (scripts/setup installs them)";
  ExportRos1("omni_controller");
  const auto jumps = [&](const std::string& before_ms) {
    const std::string out = dir / ("phase" + before_ms + ".jsonl");
    const Node node({"__name:=omni_controller", "_shape:=square", "_speed:=0.5"}, dir / "node.log");
    const pid_t robot = StartRobot(out, {"--before-tick-ms", before_ms, "--duration", "10", "--stop-after", "7"});
    EXPECT_TRUE(WaitForMotion(out));
    EXPECT_GE(WaitFor(robot, 40.0), 0);
    const RobotLog log = ReadRobotLog(out);
    double first = -1.0, sum = 0.0;
    int n = 0;
    for (std::size_t i = 1; i < log.commands.size(); ++i) {
      const auto &a = log.commands[i - 1], &b = log.commands[i];
      if (first < 0.0 && Moving(b)) first = b.t;
      if (first < 0.0 || b.t < first + 2.0 || b.t > first + 6.5) continue;  // phase locked, before the stop
      sum += std::pow(b.v - a.v, 2) + std::pow(b.vn - a.vn, 2);
      ++n;
    }
    EXPECT_GT(n, 100);
    return std::sqrt(sum / std::max(n, 1));
  };
  const double good = jumps("20"), bad = jumps("1");
  std::printf("cmd_vel jumps between ticks, RMS: odometry 20 ms before the tick %.4f m/s, 1 ms before %.4f m/s\n", good,
              bad);
  EXPECT_LT(bad, 2.0 * good);
}

// The node stopped for 150 ms (SIGSTOP): no burst of ticks when it resumes. The ticks' own times
// (the reference's stamps) are checked, not the arrivals, which a loaded machine may bunch.
TEST_F(Ros1, AStallGivesNoBurstOfTicks) {
  if (!HavePython()) GTEST_SKIP() << "python3-rospy / python3-nav-msgs missing (scripts/setup installs them)";
  ExportRos1("omni_controller");
  // A stall that the ticks' stamps do not show (the machine's scheduling kept the 150 ms from
  // landing between two ticks) is made again, at most three times; a burst after any is a failure.
  double longest = 0.0;
  for (int attempt = 1; attempt <= 3 && longest <= 0.12; ++attempt) {
    const std::string log_file = dir / ("stall" + std::to_string(attempt) + ".log");
    const Node node({"__name:=omni_controller", "_shape:=square", "_speed:=0.5"}, log_file);
    const std::string out = dir / ("stall" + std::to_string(attempt) + ".jsonl");
    const pid_t robot = StartRobot(out, {"--duration", "30"});
    ASSERT_TRUE(WaitForMotion(out)) << ReadFile(log_file);
    std::this_thread::sleep_for(std::chrono::milliseconds(1000));
    ASSERT_EQ(::kill(node.pid, SIGSTOP), 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    ASSERT_EQ(::kill(node.pid, SIGCONT), 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(1000));
    EXPECT_EQ(WaitFor(node.pid, 0.0), -1) << "the node is not running: " << ReadFile(log_file);
    Stop(robot);
    const RobotLog log = ReadRobotLog(out);
    double tightest = 1.0;
    const auto& ticks = log.reference_stamps;
    EXPECT_GT(ticks.size(), 10u);
    longest = 0.0;
    for (std::size_t i = 1; i < ticks.size(); ++i) {
      tightest = std::min(tightest, ticks[i].second - ticks[i - 1].second);
      longest = std::max(longest, ticks[i].second - ticks[i - 1].second);
    }
    EXPECT_GE(tightest, 0.01) << "two ticks " << tightest * 1e3 << " ms apart after the stall";
    std::printf("attempt %d: after a 150 ms stall, closest ticks %.1f ms apart, longest gap %.0f ms\n", attempt,
                tightest * 1e3, longest * 1e3);
  }
  EXPECT_GT(longest, 0.12) << "the stall never showed in the ticks' stamps";
}

// A stamped Path is played on its stamps (0.25 m/s here, ~speed 1), and an empty Path cancels.
TEST_F(Ros1, StampedPathIsTimedAndAnEmptyPathStops) {
  if (!HavePython()) GTEST_SKIP() << "python3-rospy / python3-nav-msgs missing (scripts/setup installs them)";
  ExportRos1("omni_controller");
  const Node node({"__name:=omni_controller"}, dir / "node.log");
  const std::string out = dir / "path.jsonl";
  const pid_t robot = Spawn({"/usr/bin/python3", SourceDir() + "/tests/ros1/test_robot.py", "--out", out, "--duration", "30"},
                            out + ".stderr");
  ros::NodeHandle nh;
  ros::Publisher path_pub = nh.advertise<nav_msgs::Path>("path", 1, true);
  std::vector<std::pair<double, double>> refs;  // wall time, x
  ros::Subscriber ref_sub = nh.subscribe<geometry_msgs::PoseStamped>(
      "reference", 100, [&](const geometry_msgs::PoseStamped::ConstPtr& m) {
        refs.emplace_back(ros::WallTime::now().toSec(), m->pose.position.x);
      });
  std::string state;
  ros::Subscriber state_sub = nh.subscribe<std_msgs::String>(
      "omni_controller/state", 10, [&](const std_msgs::String::ConstPtr& m) { state = m->data; });
  ASSERT_TRUE(SpinUntil([&] { return path_pub.getNumSubscribers() > 0 && ref_sub.getNumPublishers() > 0 && !state.empty(); },
                        kStartupTimeout))
      << ReadFile(dir / "node.log");
  nav_msgs::Path path;
  path.header.frame_id = "odom";
  const ros::Time t0 = ros::Time::now();
  for (int k = 0; k <= 10; ++k) {
    geometry_msgs::PoseStamped p;
    p.header.stamp = t0 + ros::Duration(0.4 * k);  // 0.1 m every 0.4 s: 0.25 m/s
    p.pose.position.x = 0.1 * k;
    p.pose.orientation.w = 1.0;
    path.poses.push_back(p);
  }
  path_pub.publish(path);
  ASSERT_TRUE(SpinUntil([&] { return !refs.empty(); }, kTickTimeout)) << ReadFile(dir / "node.log");
  (void)SpinUntil([] { return false; }, 2.0);
  const double start = refs.front().first;
  const auto at = std::find_if(refs.begin(), refs.end(), [&](const auto& r) { return r.first - start >= 1.6; });
  ASSERT_NE(at, refs.end());
  EXPECT_NEAR(at->second, 0.25 * (at->first - start), 0.05) << "the reference runs at 0.25 m/s";
  EXPECT_EQ(state, "running");
  // Cancel with an empty path: the robot's last command is zero, the state latched "cancelled".
  path.poses.clear();
  path_pub.publish(path);
  ASSERT_TRUE(SpinUntil([&] { return state == "cancelled"; }, kTickTimeout)) << ReadFile(dir / "node.log");
  (void)SpinUntil([] { return false; }, 0.5);
  Stop(robot);
  const RobotLog log = ReadRobotLog(out);
  ASSERT_FALSE(log.commands.empty());
  EXPECT_FALSE(Moving(log.commands.back()));
  // A path in another frame is refused, not reinterpreted.
  path.header.frame_id = "map";
  path.poses.resize(3);
  path_pub.publish(path);
  (void)SpinUntil([] { return false; }, 0.5);
  EXPECT_TRUE(Has(ReadFile(dir / "node.log"), "path: frame 'map' is not the odometry's frame 'odom'")) << ReadFile(dir / "node.log");
}

// True once `rosbag record` (stopped) has closed `bag` (no `.active` file left), within 10 s.
bool BagClosed(const std::string& bag) {
  const auto closed = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while ((!std::filesystem::exists(bag) || std::filesystem::exists(bag + ".active")) &&
         std::chrono::steady_clock::now() < closed) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return std::filesystem::exists(bag);
}

// The manifest of a recorded square run at 0.5 m/s, M = 5, in run.bag beside it: the reference's
// messages are the rows, the odometry's pose joined at their stamps.
constexpr const char* kRecordedSquareManifest =
    "format: omnitune-dataset/1\nname: recorded\n"
    "robot: {kinematics: omni3, wheel_distance: 0.191367, wheel_diameter: 0.098566, wheel_signs: [-1, -1, -1]}\n"
    "channels:\n  theta_r: 2 * atan2(rqz, rqw)\n  theta: 2 * atan2(qz, qw)\n"
    "experiments:\n"
    "  - kind: trajectory_run\n    file: run.bag\n    trajectory: square\n    speed: 0.5\n    window: 5\n"
    "    pose: [x, y, theta]\n    reference: [x_r, y_r, theta_r]\n"
    "    read:\n      topic: /reference\n"
    "      fields: {t: header.stamp, x_r: pose.position.x, y_r: pose.position.y, rqz: pose.orientation.z, "
    "rqw: pose.orientation.w}\n"
    "      join:\n        topic: /odom\n        time: t_odom\n"
    "        fields: {t_odom: header.stamp, x: pose.pose.position.x, y: pose.pose.position.y, "
    "qz: pose.pose.orientation.z, qw: pose.pose.orientation.w}\n";

// `rosbag record /odom /reference` of a run goes straight into `omnitune score`: the reference's
// messages are the rows, the odometry's pose joined at their stamps (read.join).
TEST_F(Ros1, ARecordedRunIsScoredFromItsBag) {
  if (!HavePython()) GTEST_SKIP() << "python3-rospy / python3-nav-msgs missing (scripts/setup installs them)";
  ExportRos1("omni_controller");
  const std::string bag = dir / "run.bag";
  const pid_t recorder = Spawn({"rosbag", "record", "-O", bag, "/odom", "/reference", "__name:=run_recorder"},
                               dir / "record.log");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // the recorder subscribes first
  const Node node({"__name:=omni_controller", "_shape:=square", "_speed:=0.5"}, dir / "node.log");
  const std::string out = dir / "robot.jsonl";
  const double duration =
      static_cast<double>(trajectory::GenerateReferenceTrajectory(trajectory::ReferenceShape::kSquare).size()) * 0.04 / 0.5;
  const pid_t robot = StartRobot(out, {"--duration", std::to_string(duration + 6.0)});
  ASSERT_TRUE(WaitForMotion(out)) << ReadFile(dir / "node.log");
  ASSERT_GE(WaitFor(robot, duration + 40.0), 0);
  Stop(recorder);
  ASSERT_TRUE(BagClosed(bag)) << ReadFile(dir / "record.log");
  const std::string manifest = dir / "run.yaml";
  WriteFile(manifest, kRecordedSquareManifest);
  const CliResult r = RunCli("--json score '" + manifest + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto& run = j["runs"][0];
  const double e_d_avg = run["metrics"]["e_d_avg"].get<double>(), e_d_max = run["metrics"]["e_d_max"].get<double>();
  std::printf("recorded run scored from its bag: %d samples, e_d_avg %.4f m, e_d_max %.4f m\n",
              run["metrics"]["samples"].get<int>(), e_d_avg, e_d_max);
  EXPECT_GT(run["metrics"]["samples"].get<int>(), 100);
  EXPECT_LT(e_d_avg, 0.05);
  EXPECT_GT(e_d_avg, 0.0);
  EXPECT_LT(e_d_max, 0.25);
  // The join names what is wrong.
  WriteFile(manifest, Replace(ReadFile(manifest), "time: t_odom", "time: t_nope"));
  const CliResult bad = RunCli("score '" + manifest + "'");
  EXPECT_EQ(bad.code, 2);
  EXPECT_TRUE(Has(bad.err, "read.join.time: found 't_nope', expected one of its fields")) << bad.err;
}

// /diagnostics while running (tick rate, state), then the ~cancel service: zero command at once,
// state "cancelled" in the latched topic and in the diagnostics.
TEST_F(Ros1, DiagnosticsReportTheRunAndCancelStopsIt) {
  if (!HavePython()) GTEST_SKIP() << "python3-rospy / python3-nav-msgs missing (scripts/setup installs them)";
  ExportRos1("omni_controller");
  const Node node({"__name:=omni_controller", "_shape:=square", "_speed:=0.5"}, dir / "node.log");
  const std::string out = dir / "cancel.jsonl";
  const pid_t robot = StartRobot(out, {"--duration", "30"});
  ros::NodeHandle nh;
  std::map<std::string, std::string> values;
  int level = -1;
  ros::Subscriber diag_sub = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      "/diagnostics", 10, [&](const diagnostic_msgs::DiagnosticArray::ConstPtr& m) {
        for (const auto& st : m->status) {
          if (st.name != "omnitune_ros1_node: /omni_controller") continue;
          level = st.level;
          for (const auto& kv : st.values) values[kv.key] = kv.value;
        }
      });
  ASSERT_TRUE(WaitForMotion(out)) << ReadFile(dir / "node.log");
  values.clear();
  ASSERT_TRUE(SpinUntil([&] { return values.count("tick rate [Hz]") && values["state"] == "running" &&
                                      std::stod(values["tick rate [Hz]"]) > 0.0; },
                        kTickTimeout + 3.0));
  values.clear();
  ASSERT_TRUE(SpinUntil([&] { return values.count("tick rate [Hz]"); }, kTickTimeout));
  const double rate = std::stod(values["tick rate [Hz]"]);
  EXPECT_NEAR(rate, 25.0, 3.0);  // one tick per 0.04 s pose period
  EXPECT_EQ(values["watchdog trips"], "0");
  EXPECT_LT(std::stod(values["distance error [m]"]), 0.05);
  EXPECT_EQ(level, diagnostic_msgs::DiagnosticStatus::OK);
  std_srvs::Trigger trigger;
  ASSERT_TRUE(ros::service::call("/omni_controller/cancel", trigger));
  EXPECT_TRUE(trigger.response.success);
  EXPECT_EQ(trigger.response.message, "cancelled (was running)");
  values.clear();
  ASSERT_TRUE(SpinUntil([&] { return values.count("state") && values["state"] == "cancelled"; }, kTickTimeout));
  (void)SpinUntil([] { return false; }, 0.3);
  Stop(robot);
  const RobotLog log = ReadRobotLog(out);
  ASSERT_FALSE(log.commands.empty());
  EXPECT_FALSE(Moving(log.commands.back()));
  EXPECT_TRUE(std::any_of(log.states.begin(), log.states.end(), [](const auto& s) { return s.second == "cancelled"; }));
  std::printf("diagnostics while running: %.1f Hz; cancelled through ~cancel\n", rate);
}

TEST_F(Ros1, NodeOptionsAreTypeCheckedWithExitCode2) {
  ExportRos1("opts");
  const std::string bin = std::string(OMNITUNE_BIN_DIR) + "/omnitune_ros1_node";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"_speed:=fast"}, "/opts/speed: found the string 'fast', expected a number in (0, 10] [m/s]"},
      {{"_run_wheel_pi:=yes"}, "/opts/run_wheel_pi: found the string 'yes', expected true or false"},
      {{"_trigger:=sometimes"}, "/opts/trigger: found the string 'sometimes', expected timer or odometry"},
      {{"_odometry_timeout:=0.001"}, "odometry_timeout: found 0.001 s, expected in [0.04, 10] s"},
      {{"_max_linear_speed:=-1"}, "/opts/max_linear_speed: found -1, expected a number in (0, 100] [m/s]"},
      {{"_shape:=circle"}, "/opts/shape: "},
  };
  int k = 0;
  for (const auto& [args, message] : cases) {
    std::vector<std::string> argv = {bin, "__name:=opts"};
    argv.insert(argv.end(), args.begin(), args.end());
    const std::string log = dir / ("opts" + std::to_string(k++) + ".log");
    EXPECT_EQ(WaitFor(Spawn(argv, log), kStartupTimeout), 2) << args[0] << ": " << ReadFile(log);
    EXPECT_TRUE(Has(ReadFile(log), message)) << ReadFile(log);
    // A private parameter set on the command line stays on the server: clear it for the next case.
    const std::string name = args[0].substr(1, args[0].find(":=") - 1);
    (void)std::system(("rosparam delete /opts/" + name + " >/dev/null 2>&1").c_str());
  }
  for (const char* period : {"1000.0", "1.0e-09"}) {
    ASSERT_EQ(std::system(("rosparam set /opts/pose/period " + std::string(period)).c_str()), 0);
    const std::string log = dir / "period.log";
    EXPECT_EQ(WaitFor(Spawn({bin, "__name:=opts"}, log), kStartupTimeout), 2) << ReadFile(log);
    EXPECT_TRUE(Has(ReadFile(log), "/opts/pose/period: found")) << ReadFile(log);
  }
}

// ---- ROS 1 bags as a log source --------------------------------------------------------------

// Little-endian ROS 1 wire format.
struct Wire {
  std::vector<std::uint8_t> bytes;
  template <typename T>
  void Put(T v) {
    std::uint8_t raw[sizeof v];
    std::memcpy(raw, &v, sizeof v);
    bytes.insert(bytes.end(), raw, raw + sizeof v);
  }
  void Header(std::uint32_t seq, double t) {
    Put(seq);
    const ros::Time stamp(t);
    Put(stamp.sec);
    Put(stamp.nsec);
    Put(std::uint32_t{4});
    bytes.insert(bytes.end(), {'b', 'a', 's', 'e'});
  }
};

constexpr const char* kHeaderDefinition =
    "================================================================================\n"
    "MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n";

// The wheel-motor log of the simulated robot as a custom message with a variable-length array of
// a nested custom type (and a constant, which takes no space on the wire).
constexpr const char* kMotorsDefinition =
    "# One row of the simulated 5DPO robot's motor log (10 ms).\n"
    "Header header\nfloat64 vbatt  # battery [V]\nMotor[] motors\n";
constexpr const char* kMotorDefinition =
    "================================================================================\n"
    "MSG: omnitune_sim/Motor\nint8 MAX_PWM_BITS=10\nint16 pwm\nint32 ticks  # encoder ticks in the period\n"
    "float64 angular_speed\n";
// The body log: fixed-length arrays and a nested type from another package.
constexpr const char* kBodyDefinition =
    "Header header\nint32[3] enc\nint16[3] pwm\nfloat64[3] w_ref\ngeometry_msgs/Vector3 body_ref\nfloat64 vbatt\n";
constexpr const char* kVector3Definition =
    "================================================================================\n"
    "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";

std::int64_t Whole(double x) {
  EXPECT_EQ(x, std::round(x)) << "a log value that should be an integer";
  return static_cast<std::int64_t>(std::llround(x));
}

RawMessage MotorsMessage(const ident::CsvTable& t, std::size_t r) {
  Wire w;
  w.Header(static_cast<std::uint32_t>(r), t.columns[0][r]);
  w.Put(t.columns[1][r]);  // vbatt
  w.Put(std::uint32_t{3});
  for (std::size_t m = 0; m < 3; ++m) {
    w.Put(static_cast<std::int16_t>(Whole(t.columns[2 + m][r])));   // pwm1..3
    w.Put(static_cast<std::int32_t>(Whole(t.columns[8 + m][r])));   // o1..3
    w.Put(t.columns[14 + m][r]);                                     // wWh1..3
  }
  return {w.bytes};
}

RawMessage BodyMessage(const ident::CsvTable& t, std::size_t r) {
  // t, enc1..3, pwm1..3, w_ref1..3, v_ref, vn_ref, w_ref, vbatt
  Wire w;
  w.Header(static_cast<std::uint32_t>(r), t.columns[0][r]);
  for (std::size_t m = 0; m < 3; ++m) w.Put(static_cast<std::int32_t>(Whole(t.columns[1 + m][r])));
  for (std::size_t m = 0; m < 3; ++m) w.Put(static_cast<std::int16_t>(Whole(t.columns[4 + m][r])));
  for (std::size_t m = 0; m < 3; ++m) w.Put(t.columns[7 + m][r]);
  for (std::size_t m = 0; m < 3; ++m) w.Put(t.columns[10 + m][r]);
  w.Put(t.columns[13][r]);
  return {w.bytes};
}

struct Log {
  std::string motion, csv, topic;
  bool body = false;
};

const std::vector<Log>& Logs() {
  static const std::vector<Log> logs = {
      {"v", "motors/run_pwm_v.csv", "/motors/v", false},  {"vn", "motors/run_pwm_vn.csv", "/motors/vn", false},
      {"w", "motors/run_pwm_w.csv", "/motors/w", false},  {"v", "body/v.csv", "/body/v", true},
      {"vn", "body/vn.csv", "/body/vn", true},            {"w", "body/w.csv", "/body/w", true}};
  return logs;
}

const char* kBodyColumns = "[t, enc1, enc2, enc3, pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, vn_ref, w_ref, vbatt]";

constexpr const char* kMotorsFields =
    "t: header.stamp, vbatt: vbatt, pwm1: motors[0].pwm, pwm2: motors[1].pwm, pwm3: motors[2].pwm, "
    "o1: motors[0].ticks, o2: motors[1].ticks, o3: motors[2].ticks";
constexpr const char* kBodyFields =
    "t: header.stamp, enc1: enc[0], enc2: enc[1], enc3: enc[2], pwm1: pwm[0], pwm2: pwm[1], pwm3: pwm[2], "
    "v_ref: body_ref.x, vn_ref: body_ref.y, w_ref: body_ref.z, vbatt: vbatt";

std::string ManifestHead() {
  return "format: omnitune-dataset/1\nname: sim-5dpo\n"
         "robot: {kinematics: omni3, wheel_distance: 0.191367, wheel_diameter: 0.098566, wheel_signs: [-1, -1, -1]}\n"
         "channels:\n"
         "  V1: pwm1 * vbatt / 1023\n  V2: pwm2 * vbatt / 1023\n  V3: pwm3 * vbatt / 1023\n"
         "  w1: o1 * 2 * _pi / 12288 / 0.01\n  w2: o2 * 2 * _pi / 12288 / 0.01\n  w3: o3 * 2 * _pi / 12288 / 0.01\n"
         "experiments:\n";
}

// The same six step experiments, from the CSV logs or from the bag (`read` differs only).
std::string Manifest(const std::string& bag) {
  std::string s = ManifestHead();
  for (const Log& l : Logs()) {
    s += "  - kind: " + std::string(l.body ? "body_step" : "wheel_step") + "\n    motion: " + l.motion + "\n";
    s += "    file: " + (bag.empty() ? SourceDir() + "/datasets/sim-5dpo/" + l.csv : bag) + "\n";
    if (!bag.empty()) {
      // Block style: in a flow mapping `[` would open a list, so paths there need quotes.
      const std::string fields = l.body ? kBodyFields : kMotorsFields;
      std::string block;
      for (std::size_t at = 0, comma; at < fields.size(); at = comma + 2) {
        comma = fields.find(", ", at);
        if (comma == std::string::npos) comma = fields.size();
        block += "        " + fields.substr(at, comma - at) + "\n";
      }
      s += "    read:\n      topic: " + l.topic + "\n      fields:\n" + block;
    } else if (l.body) {
      s += "    read:\n      header: false\n      columns: " + std::string(kBodyColumns) + "\n";
    }
    if (l.body) {
      s += "    channels:\n      w1: enc1 * 2 * _pi / 12288 / 0.01\n      w2: enc2 * 2 * _pi / 12288 / 0.01\n"
           "      w3: enc3 * 2 * _pi / 12288 / 0.01\n    body_velocity: [w1, w2, w3]\n";
      s += "    input: " + l.motion + "_ref\n    output: " + l.motion + "\n";
    } else if (l.motion == "v") {
      s += "    input: [V1, V2]\n    output: [w1, w2]\n";
    } else {
      s += "    input: [V1, V2, V3]\n    output: [w1, w2, w3]\n";
    }
  }
  return s;
}

// Publishes the six simulated logs on six topics while a real `rosbag record` records them.
TEST_F(Ros1, BagRecordedFromTheSimulatedRobotGivesTheSameModelsAsTheCsvLogs) {
  const std::string bag = dir / "sim.bag";
  ros::NodeHandle nh;
  std::vector<ros::Publisher> pubs;
  std::vector<ident::CsvTable> tables;
  for (const Log& l : Logs()) {
    RawMessage::type = l.body ? "omnitune_sim/BodyLog" : "omnitune_sim/Motors";
    RawMessage::md5 = l.body ? "0123456789abcdef0123456789abcdef" : "fedcba9876543210fedcba9876543210";
    RawMessage::definition = l.body ? std::string(kBodyDefinition) + kHeaderDefinition + kVector3Definition
                                    : std::string(kMotorsDefinition) + kHeaderDefinition + kMotorDefinition;
    pubs.push_back(nh.advertise<RawMessage>(l.topic, 2000));
    ident::CsvOptions csv;
    csv.header = !l.body;
    tables.push_back(ident::ReadCsv(SourceDir() + "/datasets/sim-5dpo/" + l.csv, csv));
  }
  // One recording: a real `rosbag record` of the six topics while the logs are published, row by
  // row across the topics. Returns what is missing ("" when every message is in the bag).
  const auto record = [&](int attempt) -> std::string {
    std::filesystem::remove(bag);
    std::vector<std::string> argv = {"rosbag", "record", "-O", bag, "__name:=omnitune_recorder" + std::to_string(attempt)};
    for (const Log& l : Logs()) argv.push_back(l.topic);
    const pid_t recorder = Spawn(argv, dir / "record.log");
    if (recorder <= 0) return "cannot start rosbag record";
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(kStartupTimeout);
    for (const ros::Publisher& p : pubs) {
      while (p.getNumSubscribers() == 0 && std::chrono::steady_clock::now() < end) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    std::size_t rows = 0;
    for (const auto& t : tables) rows = std::max(rows, t.rows());
    for (std::size_t r = 0; r < rows; ++r) {
      for (std::size_t k = 0; k < Logs().size(); ++k) {
        if (r < tables[k].rows()) pubs[k].publish(Logs()[k].body ? BodyMessage(tables[k], r) : MotorsMessage(tables[k], r));
      }
      // rosbag record's subscriber queue holds 100 messages per topic: at 2 ms per row the
      // recorder may stall for 200 ms before one is lost.
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    std::this_thread::sleep_for(std::chrono::seconds(2));
    Stop(recorder);
    // `rosbag record` is a script around the recorder process, which may still be closing the
    // bag (renaming sim.bag.active) when the script has exited.
    const auto closed = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while ((!std::filesystem::exists(bag) || std::filesystem::exists(bag + ".active")) &&
           std::chrono::steady_clock::now() < closed) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (!std::filesystem::exists(bag)) return "no bag written: " + ReadFile(dir / "record.log");
    std::string missing;
    for (std::size_t k = 0; k < Logs().size(); ++k) {
      ident::BagOptions o;
      o.topic = Logs()[k].topic;
      o.fields = {{"t", "header.stamp"}};
      const std::size_t n = ident::ReadBag(bag, o).rows();
      if (n != tables[k].rows()) missing += o.topic + ": " + std::to_string(n) + " of " + std::to_string(tables[k].rows()) + "; ";
    }
    return missing;
  };
  // A message lost by the recorder on a loaded machine is rosbag's queue, not what is tested here:
  // such a recording is made again (at most three times), and the test fails if none is complete.
  std::string missing = "not recorded";
  for (int attempt = 1; attempt <= 3 && !missing.empty(); ++attempt) {
    missing = record(attempt);
    if (!missing.empty()) std::printf("recording %d incomplete (%s), recording again\n", attempt, missing.c_str());
  }
  ASSERT_EQ(missing, "");
  // Every message arrived, in order, with the values of the log.
  for (std::size_t k = 0; k < Logs().size(); ++k) {
    ident::BagOptions o;
    o.topic = Logs()[k].topic;
    o.fields = {{"t", "header.stamp"}, {"vbatt", "vbatt"}};
    const ident::CsvTable t = ident::ReadBag(bag, o);
    ASSERT_EQ(t.rows(), tables[k].rows()) << o.topic;
    EXPECT_EQ(t.columns[1], tables[k].columns[Logs()[k].body ? 13 : 1]) << o.topic;
  }
  const std::string csv_manifest = dir / "csv.yaml", bag_manifest = dir / "bag.yaml";
  WriteFile(csv_manifest, Manifest(""));
  WriteFile(bag_manifest, Manifest(bag));
  const CliResult from_csv = RunCli("--json ident '" + csv_manifest + "' -o '" + dir / "csv_models.json" + "'");
  const CliResult from_bag = RunCli("--json ident '" + bag_manifest + "' -o '" + dir / "bag_models.json" + "'");
  ASSERT_EQ(from_csv.code, 0) << from_csv.err;
  ASSERT_EQ(from_bag.code, 0) << from_bag.err;
  const auto a = nlohmann::json::parse(from_csv.out), b = nlohmann::json::parse(from_bag.out);
  // Same numbers in, same fits out; the only difference is the time column, t from the log
  // versus header.stamp (sec + nsec 1e-9), which can differ by one ulp. 1e-9 relative on every
  // fitted figure is far below the fits' own confidence intervals (percent).
  ASSERT_EQ(a["segments"].size(), b["segments"].size());
  ASSERT_GE(a["segments"].size(), 6u);
  for (std::size_t k = 0; k < a["segments"].size(); ++k) {
    for (const char* f : {"K", "tau", "L", "t_step"}) {
      const double x = a["segments"][k][f].get<double>(), y = b["segments"][k][f].get<double>();
      EXPECT_NEAR(x, y, 1e-9 * std::max(1.0, std::abs(x))) << "segment " << k << " " << f;
    }
    EXPECT_EQ(a["segments"][k]["valid"], b["segments"][k]["valid"]);
  }
  for (const char* f : {"K", "tau", "L"}) {
    const double x = a["model"]["wheel"][f].get<double>(), y = b["model"]["wheel"][f].get<double>();
    EXPECT_NEAR(x, y, 1e-9 * std::max(1.0, std::abs(x))) << "wheel " << f;
    for (const char* axis : {"v", "vn", "w"}) {
      const double p = a["model"]["body"][axis][f].get<double>(), q = b["model"]["body"][axis][f].get<double>();
      EXPECT_NEAR(p, q, 1e-9 * std::max(1.0, std::abs(p))) << "body " << axis << " " << f;
    }
  }
  std::printf("wheel model from CSV: K %.9g tau %.9g; from the bag: K %.9g tau %.9g\n", a["model"]["wheel"]["K"].get<double>(),
              a["model"]["wheel"]["tau"].get<double>(), b["model"]["wheel"]["K"].get<double>(),
              b["model"]["wheel"]["tau"].get<double>());

  // Bad input: exit 2, the message locates the problem.
  WriteFile(bag_manifest, Replace(Manifest(bag), "topic: /motors/vn", "topic: /motors/nope"));
  const std::string out = " -o '" + dir / "bad.json" + "'";
  CliResult r = RunCli("ident '" + bag_manifest + "'" + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, "read.topic: found '/motors/nope', expected a topic of")) << r.err;
  EXPECT_TRUE(Has(r.err, "/motors/vn (omnitune_sim/Motors)")) << r.err;
  EXPECT_TRUE(Has(r.err, bag_manifest + ":")) << r.err;
  WriteFile(bag_manifest, Replace(Manifest(bag), "o3: motors[2].ticks", "o3: motors[2].speed"));
  r = RunCli("ident '" + bag_manifest + "'" + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, "read.fields.o3: found 'motors[2].speed', expected a numeric field of omnitune_sim/Motors")) << r.err;
  EXPECT_TRUE(Has(r.err, "header.seq, header.stamp, vbatt, motors[].pwm, motors[].ticks, motors[].angular_speed")) << r.err;
  WriteFile(bag_manifest, Replace(Manifest(bag), "o3: motors[2].ticks", "o3: motors[3].ticks"));
  r = RunCli("ident '" + bag_manifest + "'" + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, "message 1 of /motors/v: motors[3].ticks: index out of range (read.fields.o3)")) << r.err;
  const std::string truncated = dir / "cut.bag";
  const std::string bytes = ReadFile(bag);
  WriteFile(truncated, bytes.substr(0, bytes.size() / 2));
  WriteFile(bag_manifest, Manifest(truncated));
  r = RunCli("ident '" + bag_manifest + "'" + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, truncated + ": truncated bag")) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.json"));  // nothing half-written
}


// ---- identification experiments on the robot (issue 39) -----------------------------------

// The simulated robot behind topics (omnitune_ros1_sim, the Bullet plant, lock step with /clock)
// and the nodes on simulated time: `/use_sim_time` is set for them and cleared afterwards.
struct SimTime {
  SimTime() { (void)std::system("rosparam set /use_sim_time true"); }
  ~SimTime() { (void)std::system("rosparam delete /use_sim_time >/dev/null 2>&1"); }
};

pid_t StartSim(const std::string& log, const std::string& name) {
  return Spawn({std::string(OMNITUNE_BIN_DIR) + "/omnitune_ros1_sim", "__name:=" + name,
                "_robot:=" + SourceDir() + "/plant/robots/5dpo-msl.yaml"},
               log);
}

std::vector<std::string> PlayerArgs(const std::string& name, const std::string& plan, const std::string& output) {
  return {std::string(OMNITUNE_BIN_DIR) + "/omnitune_ros1_node", "__name:=" + name, "_plan:=" + plan,
          "_robot:=" + SourceDir() + "/plant/robots/5dpo-msl.yaml", "_output:=" + output};
}

std::vector<std::string> WithLimits(std::vector<std::string> args, const std::string& max_voltage = "22.6") {
  for (const std::string& a : {"_max_voltage:=" + max_voltage, std::string("_max_speed:=0.5"),
                               std::string("_max_angular_speed:=3.0"), std::string("_max_wheel_speed:=30.0"),
                               std::string("_area:=6.0")}) {
    args.push_back(a);
  }
  return args;
}

// The first-order models of a models.json: {name: {K, tau + L}}.
std::map<std::string, std::pair<double, double>> ModelsOf(const std::string& file) {
  const auto doc = nlohmann::json::parse(ReadFile(file));
  std::map<std::string, std::pair<double, double>> out;
  const auto add = [&](const std::string& name, const nlohmann::json& m) {
    out[name] = {m["K"].get<double>(), m["tau"].get<double>() + m["L"].get<double>()};
  };
  add("wheel", doc["model"]["wheel"]);
  for (const auto& [axis, m] : doc["model"]["body"].items()) add("body " + axis, m);
  return out;
}

// The whole path from "here is my robot" to a tuned controller on it, over a real roscore:
// `experiment` designs the plan, the node plays it on the simulated robot and records the logs
// and manifest, `check` passes them, the models they give match those of `simulate` on the same
// plan, `pipeline` accepts them; then the node runs the tuned controller on the same simulated
// robot, `rosbag record` keeps the run, and `score` of that bag agrees with `validate`.
TEST_F(Ros1, ExperimentPlanPlayedOnTheSimulatedRobotToATunedControllerAndBack) {
  const std::string robot = SourceDir() + "/plant/robots/5dpo-msl.yaml";
  const std::string plan = dir / "plan.yaml";
  CliResult r = RunCli("-q experiment --robot '" + robot + "' --area 6 -o '" + plan + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const SimTime sim_time;
  const std::string rec = dir / "rec";
  {
    const pid_t sim = StartSim(dir / "sim.log", "exp_sim");
    ASSERT_GT(sim, 0);
    const auto started = std::chrono::steady_clock::now();
    const pid_t player = Spawn(WithLimits(PlayerArgs("exp_player", plan, rec)), dir / "player.log");
    const int code = WaitFor(player, 240.0);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    Stop(sim);
    ASSERT_EQ(code, 0) << ReadFile(dir / "player.log");
    std::printf("plan played on the simulated robot over ROS 1 in %.1f s wall\n", wall);
  }
  ASSERT_TRUE(std::filesystem::exists(rec + "/dataset.yaml")) << ReadFile(dir / "player.log");
  EXPECT_TRUE(Has(ReadFile(dir / "player.log"), "returning to the start pose"));
  r = RunCli("-q check '" + rec + "/dataset.yaml'");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  // The models from the ROS recording against those of simulate on the same plan: K and the
  // step's lag tau + L within 3 % (tau and L trade against each other within one sample).
  r = RunCli("-q simulate --robot '" + robot + "' --plan '" + plan + "' -o '" + (dir / "sim") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_EQ(RunCli("-q ident '" + rec + "/dataset.yaml' -o '" + (dir / "rec_models.json") + "'").code, 0);
  ASSERT_EQ(RunCli("-q ident '" + (dir / "sim/dataset.yaml") + "' -o '" + (dir / "sim_models.json") + "'").code, 0);
  const auto ros_models = ModelsOf(dir / "rec_models.json"), sim_models = ModelsOf(dir / "sim_models.json");
  ASSERT_EQ(ros_models.size(), 4u);
  for (const auto& [name, m] : ros_models) {
    const auto& s = sim_models.at(name);
    std::printf("  %-8s K %.4f / %.4f (%+.2f %%), tau + L %.4f / %.4f s (%+.2f %%)  [ROS / simulate]\n", name.c_str(),
                m.first, s.first, 100.0 * (m.first / s.first - 1.0), m.second, s.second,
                100.0 * (m.second / s.second - 1.0));
    EXPECT_NEAR(m.first / s.first, 1.0, 0.03) << name;
    EXPECT_NEAR(m.second / s.second, 1.0, 0.03) << name;
  }
  const std::string pipe = dir / "pipe";
  r = RunCli("-q pipeline '" + rec + "/dataset.yaml' --robot '" + robot + "' -o '" + pipe + "'");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  ASSERT_TRUE(Has(ReadFile(pipe + "/report.md"), "| verdict | ACCEPTED"));

  // The tuned controller on the same simulated robot, its run recorded.
  (void)std::system("rosparam delete /omni_controller >/dev/null 2>&1");
  ASSERT_EQ(std::system(("rosparam load '" + pipe + "/omni_controller.ros1.yaml'").c_str()), 0);
  const std::string bag = dir / "run.bag";
  const pid_t recorder = Spawn({"rosbag", "record", "-O", bag, "/odom", "/reference", "__name:=exp_recorder"},
                               dir / "record.log");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // the recorder subscribes first
  std::string state;
  ros::NodeHandle nh;
  ros::Subscriber state_sub = nh.subscribe<std_msgs::String>(
      "omni_controller/state", 10, [&](const std_msgs::String::ConstPtr& m) { state = m->data; });
  const pid_t sim = StartSim(dir / "sim2.log", "exp_sim2");
  {
    const Node node({"__name:=omni_controller", "_trajectory:=square", "_speed:=0.5", "_run_wheel_pi:=true",
                     "_trigger:=odometry"},
                    dir / "controller.log");
    ASSERT_TRUE(SpinUntil([&] { return state == "finished"; }, 120.0)) << state << ReadFile(dir / "controller.log");
    (void)SpinUntil([] { return false; }, 0.5);
  }
  Stop(recorder);
  Stop(sim);
  ASSERT_TRUE(BagClosed(bag)) << ReadFile(dir / "record.log");
  const std::string manifest = dir / "run.yaml";
  WriteFile(manifest, kRecordedSquareManifest);
  r = RunCli("--json score '" + manifest + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto scored = nlohmann::json::parse(r.out)["runs"][0]["metrics"];
  r = RunCli("--json validate --controller '" + pipe + "/controller.yaml' --robot '" + robot +
             "' --trajectory square --speeds 0.5");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto validated = nlohmann::json::parse(r.out)["runs"][0]["metrics"];
  // The averages and the tracking indices within 10 %; the largest distance, one corner's peak,
  // within 15 %: it is 14 % lower over the topics (the node's wheel loop takes each new reference
  // at the next encoder read, validate's firmware model within the read's period).
  for (const char* metric : {"e_d_avg", "e_d_max", "e_t_avg", "e_h", "e_h_paper"}) {
    const double a = scored[metric].get<double>(), b = validated[metric].get<double>();
    std::printf("  %-9s ROS run %.4f, validate %.4f (%+.1f %%)\n", metric, a, b, 100.0 * (a / b - 1.0));
    EXPECT_NEAR(a / b, 1.0, std::string(metric) == "e_d_max" ? 0.15 : 0.10) << metric;
  }
}

// The plan mode's safety: no limits, no run; a plan beyond a limit is refused naming the
// experiment; an emergency stop zeroes the voltages and keeps the finished logs only.
TEST_F(Ros1, ExperimentPlayerRefusesPlansWithoutLimitsAndStopsOnEstop) {
  const std::string plan = dir / "plan.yaml";
  ASSERT_EQ(RunCli("-q experiment --area 6 -o '" + plan + "'").code, 0);
  pid_t p = Spawn(PlayerArgs("exp_nolimits", plan, dir / "rec0"), dir / "nolimits.log");
  EXPECT_EQ(WaitFor(p, kStartupTimeout), 2);
  EXPECT_TRUE(Has(ReadFile(dir / "nolimits.log"),
                  "missing the limits ~max_voltage, ~max_speed, ~max_angular_speed, ~max_wheel_speed, ~area"))
      << ReadFile(dir / "nolimits.log");
  p = Spawn(WithLimits(PlayerArgs("exp_low", plan, dir / "rec1"), "3"), dir / "low.log");
  EXPECT_EQ(WaitFor(p, kStartupTimeout), 2);
  EXPECT_TRUE(Has(ReadFile(dir / "low.log"), "experiments[0] (wheel_step v): asks for 4.8 V, more than ~max_voltage = 3 V"))
      << ReadFile(dir / "low.log");
  EXPECT_FALSE(std::filesystem::exists(dir / "rec1"));

  const SimTime sim_time;
  ros::NodeHandle nh;
  ros::Publisher estop = nh.advertise<std_msgs::Bool>("estop", 1, true);
  std::string state;
  std::vector<double> last;
  ros::Subscriber state_sub = nh.subscribe<std_msgs::String>(
      "exp_estop/state", 10, [&](const std_msgs::String::ConstPtr& m) { state = m->data; });
  ros::Subscriber volt_sub = nh.subscribe<std_msgs::Float64MultiArray>(
      "wheel_voltages", 100, [&](const std_msgs::Float64MultiArray::ConstPtr& m) { last = m->data; });
  const pid_t sim = StartSim(dir / "sim.log", "exp_sim3");
  p = Spawn(WithLimits(PlayerArgs("exp_estop", plan, dir / "rec2")), dir / "estop.log");
  // Into the third trial (the first two logs written), then the emergency stop.
  ASSERT_TRUE(SpinUntil([&] { return Has(state, "playing 3/"); }, 120.0)) << state << ReadFile(dir / "estop.log");
  std_msgs::Bool stop;
  stop.data = true;
  estop.publish(stop);
  EXPECT_EQ(WaitFor(p, 30.0), 1) << ReadFile(dir / "estop.log");
  (void)SpinUntil([] { return false; }, 0.5);
  Stop(sim);
  EXPECT_EQ(state, "stopped: emergency stop (estop)");
  ASSERT_FALSE(last.empty());
  for (double v : last) EXPECT_EQ(v, 0.0);
  EXPECT_TRUE(std::filesystem::exists(dir / "rec2/motors/wheel_v.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir / "rec2/motors/wheel_vn.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "rec2/motors/wheel_w.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "rec2/dataset.yaml"));  // no manifest of a stopped plan
}


// The plan mode against a robot that shares no code with omnitune (tests/ros1/motor_robot.py:
// its own motors, dead zone, encoders and odometry, on the wall clock): a short plan is played and
// identifies that robot's motors; a drifting odometry and encoder reads that stop end the plan
// with zero voltages.
TEST_F(Ros1, ExperimentPlayerOnAnIndependentMotorRobot) {
  if (!HavePython()) GTEST_SKIP() << "python3-rospy / python3-nav-msgs missing (scripts/setup installs them)";
  (void)std::system("rosparam delete /use_sim_time >/dev/null 2>&1");
  const std::string plan = dir / "short.yaml";
  WriteFile(plan,
            "format: omnitune-plan/1\nname: short\nseed: 1\nexperiments:\n"
            "  - {kind: wheel_step, motion: w, file: motors/wheel_w.csv, levels: [4.0, 2.8, 4.0, 2.8], hold: 0.8, "
            "lead: 0.3}\n"
            "  - {kind: deadzone, motion: w, file: deadzone/dz_w.csv, start: 0.5, step: 0.25, stop: 2.5, hold: 0.6, "
            "rest: 0.2, lead: 1.0}\n"
            "  - {kind: body_step, motion: v, file: body/body_v.csv, levels: [0.1, 0.2], hold: 0.8, lead: 0.3}\n");
  const auto robot = [&](const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> argv = {"/usr/bin/python3", SourceDir() + "/tests/ros1/motor_robot.py", "--out",
                                     dir / (name + ".jsonl"), "--duration", "60", "__name:=" + name};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return Spawn(argv, dir / (name + ".log"));
  };
  const auto last_volts = [&](const std::string& name) {
    std::vector<double> last;
    std::istringstream in(ReadFile(dir / (name + ".jsonl")));
    std::string line;
    while (std::getline(in, line)) {
      const auto j = nlohmann::json::parse(line, nullptr, false);
      if (j.is_object() && j.contains("volts")) last = j["volts"].get<std::vector<double>>();
    }
    return last;
  };
  {
    const pid_t r = robot("motor_robot", {});
    const pid_t p = Spawn(WithLimits(PlayerArgs("exp_indep", plan, dir / "rec")), dir / "indep.log");
    EXPECT_EQ(WaitFor(p, 90.0), 0) << ReadFile(dir / "indep.log");
    Stop(r);
  }
  ASSERT_TRUE(std::filesystem::exists(dir / "rec/dataset.yaml")) << ReadFile(dir / "indep.log");
  for (double v : last_volts("motor_robot")) EXPECT_EQ(v, 0.0);
  CliResult c = RunCli("--json ident '" + (dir / "rec/dataset.yaml") + "' -o '" + (dir / "m.json") + "'");
  ASSERT_EQ(c.code, 0) << c.err;
  const auto models = nlohmann::json::parse(ReadFile(dir / "m.json"));
  const double K = models["model"]["wheel"]["K"], tau = models["model"]["wheel"]["tau"];
  std::printf("independent motor robot (K 2.7 rad/s/V, tau 0.15 s, dead zone 1.5 V): identified K %.3f, tau %.3f s\n",
              K, tau);
  EXPECT_NEAR(K / 2.7, 1.0, 0.05);
  EXPECT_NEAR(tau / 0.15, 1.0, 0.15);
  c = RunCli("--json deadzone '" + (dir / "rec/dataset.yaml") + "' -o '" + (dir / "dz.json") + "'");
  ASSERT_EQ(c.code, 0) << c.err;
  const double dz = nlohmann::json::parse(ReadFile(dir / "dz.json"))["statistics"]["w"]["median"];
  std::printf("  dead zone %.3f V (staircase steps of 0.25 V)\n", dz);
  EXPECT_NEAR(dz, 1.5, 0.26);

  // Odometry drifting out of a 1 m square: stopped, zero voltages, no manifest.
  {
    const pid_t r = robot("drift_robot", {"--drift", "0.5"});
    std::vector<std::string> args = WithLimits(PlayerArgs("exp_drift", plan, dir / "rec_drift"));
    for (auto& arg : args) {
      if (arg.rfind("_area:=", 0) == 0) arg = "_area:=1.0";
    }
    const pid_t p = Spawn(args, dir / "drift.log");
    EXPECT_EQ(WaitFor(p, 60.0), 1) << ReadFile(dir / "drift.log");
    Stop(r);
  }
  EXPECT_TRUE(Has(ReadFile(dir / "drift.log"), "the odometry left the area")) << ReadFile(dir / "drift.log");
  for (double v : last_volts("drift_robot")) EXPECT_EQ(v, 0.0);
  EXPECT_FALSE(std::filesystem::exists(dir / "rec_drift/dataset.yaml"));
  // Encoder reads that stop: stopped after ~timeout, zero voltages.
  {
    const pid_t r = robot("silent_robot", {"--stop-after", "0.5"});
    const pid_t p = Spawn(WithLimits(PlayerArgs("exp_silent", plan, dir / "rec_silent")), dir / "silent.log");
    EXPECT_EQ(WaitFor(p, 60.0), 1) << ReadFile(dir / "silent.log");
    Stop(r);
  }
  EXPECT_TRUE(Has(ReadFile(dir / "silent.log"), "no encoder reads for")) << ReadFile(dir / "silent.log");
  for (double v : last_volts("silent_robot")) EXPECT_EQ(v, 0.0);
}

}  // namespace
}  // namespace omnitune::testing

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
#include <nav_msgs/Odometry.h>
#include <netinet/in.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <signal.h>
#include <std_msgs/Float64MultiArray.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "omnitune/control/runtime_file.h"
#include "omnitune/plant/plant.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/tuning/reference_trajectories.h"
#include "omnitune/tuning/validation.h"
#include "ros1_params.h"
#include "testing/test_util.h"
#include "tuning/paper_fixtures.h"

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
    WriteFile(dir / "models.json", kPaperModelsJson);
    WriteFile(dir / "deadzone.json", kPaperDeadzoneJson);
    const CliResult r = RunCli("-q tune --models '" + dir / "models.json" + "' --deadzone '" + dir / "deadzone.json" +
                               "' -o '" + controller + "'");
    ASSERT_EQ(r.code, 0) << r.err;
  }

  std::string ExportRos1(const std::string& ns) {
    const std::string file = dir / (ns + ".yaml");
    const CliResult r = RunCli("export --controller '" + controller + "' --format ros1 --namespace " + ns + " -o '" + file + "'");
    EXPECT_EQ(r.code, 0) << r.err;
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
  const tuning::ReferenceShape shape = tuning::ReferenceShape::kSquareVaryingHeading;
  const double speed = 0.75;

  const std::string bin = std::string(OMNITUNE_BIN_DIR) + "/omnitune_ros1_node";
  const pid_t node = Spawn({bin, "__name:=omni_controller", "_trajectory:=square-th", "_speed:=0.75", "_trigger:=odometry"},
                           dir / "node.log");
  ASSERT_GT(node, 0);
  struct Guard {
    pid_t pid;
    ~Guard() { Stop(pid); }
  } guard{node};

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
  const auto spin_until = [&](auto done, double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (!done()) {
      if (std::chrono::steady_clock::now() > end) return false;
      ros::getGlobalCallbackQueue()->callAvailable(ros::WallDuration(0.001));
    }
    return true;
  };
  ASSERT_TRUE(spin_until([&] { return odom_pub.getNumSubscribers() > 0 && refs_sub.getNumPublishers() > 0 &&
                                      ref_sub.getNumPublishers() > 0; },
                         kStartupTimeout))
      << ReadFile(dir / "node.log");

  const control::WheelPiParams pi_params = tuning::WheelPiParamsFrom(config);
  const int n = static_cast<int>(robot.wheels.size());
  std::vector<control::WheelPi> pis(static_cast<std::size_t>(n), control::WheelPi(pi_params));
  const double h = pi_params.period;
  const int ticks_per_pose = static_cast<int>(std::lround(config.pose.period / h));
  control::Trajectory trajectory;
  trajectory.poses = tuning::GenerateReferenceTrajectory(shape);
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
      ASSERT_TRUE(spin_until([&] { return refs_count > before && reference.header.stamp == odom.header.stamp; },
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
  const tuning::TrackingMetrics over_ros =
      tuning::ComputeTrackingMetrics(robot_poses, reference_poses, reference_poses, tuning::TrackingTolerances{});

  tuning::ValidationCase run;
  run.shape = shape;
  run.speed = speed;
  tuning::ValidationOptions options;
  options.seed = 1;
  const tuning::ValidationResult in_process = tuning::RunValidation(config, robot, run, options);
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

}  // namespace
}  // namespace omnitune::testing

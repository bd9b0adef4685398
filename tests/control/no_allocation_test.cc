// Every per-tick Update of omnitune::control runs without touching the heap. The test executable
// replaces the global operator new/delete with counting versions and, because Eigen allocates
// with std::malloc rather than operator new, also interposes glibc's malloc/calloc/realloc
// (forwarding to __libc_*); that part is left out under AddressSanitizer, which owns malloc.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "omnitune/control/kinematics.h"
#include "omnitune/control/pose_controller.h"
#include "omnitune/control/wheel_pi.h"

namespace {
std::atomic<long> g_allocations{0};
void* volatile g_sink = nullptr;
}  // namespace

// GCC says __SANITIZE_ADDRESS__; clang 14 only answers __has_feature(address_sanitizer).
#if defined(__SANITIZE_ADDRESS__)
#define OMNITUNE_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define OMNITUNE_UNDER_ASAN 1
#endif
#endif

#if defined(__GLIBC__) && !defined(OMNITUNE_UNDER_ASAN)
#define OMNITUNE_COUNT_MALLOC 1
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* malloc(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
}
#else
#define OMNITUNE_COUNT_MALLOC 0
#endif

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept {
  return operator new(size, tag);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace omnitune::control {
namespace {

// Counts the heap allocations made by f().
template <typename F>
long AllocationsIn(F&& f) {
  const long before = g_allocations.load();
  f();
  return g_allocations.load() - before;
}

TEST(NoAllocation, CounterSeesAllocations) {
  // The counter itself must work, or the tests below prove nothing.
  // (Through a volatile sink: a new/delete pair may otherwise be elided.)
  EXPECT_GE(AllocationsIn([] {
              g_sink = new double(1.0);
              delete static_cast<double*>(g_sink);
            }),
            1);
  EXPECT_GE(AllocationsIn([] {
              std::vector<double> v(100, 1.0);
              g_sink = v.data();
            }),
            1);
  if (OMNITUNE_COUNT_MALLOC) {
    // Eigen's dynamic matrices go through malloc, not operator new.
    EXPECT_GE(AllocationsIn([] {
                Eigen::VectorXd v = Eigen::VectorXd::Ones(100);
                g_sink = v.data();
              }),
              1);
  }
}

TEST(NoAllocation, WheelPiUpdate) {
  for (AntiWindup aw : {AntiWindup::kConditional, AntiWindup::kBackCalculation}) {
    WheelPiParams p;
    p.Kc = 0.547957;
    p.Ti = 0.208736;
    p.dead_zone = {1.3030, 0.5212};
    p.anti_windup = aw;
    WheelPi pi(p);
    double sum = 0.0;
    const long n = AllocationsIn([&] {
      for (int k = 0; k < 1000; ++k) {
        const WheelPiCommand c = pi.Update(k % 7 == 0 ? 0.0 : 100.0 * std::sin(0.01 * k), 3.0);
        sum += c.voltage + VoltageToPwm(c.voltage, 24.5);
      }
      pi.Reset();
    });
    EXPECT_EQ(n, 0);
    EXPECT_TRUE(std::isfinite(sum));
  }
}

TEST(NoAllocation, KinematicsConversions) {
  OmniKinematicsParams four;
  for (int i = 0; i < 4; ++i) four.wheels.push_back({0.3 + 1.5 * i, 0.2, 0.1, 1.0});
  const OmniKinematics kin3(OmniKinematicsParams::Omni3(0.191367, 0.098566));
  const OmniKinematics kin4(four);
  double sum = 0.0;
  const long n = AllocationsIn([&] {
    for (int k = 0; k < 1000; ++k) {
      const BodyVelocity b{0.001 * k, -0.3, 0.2};
      sum += kin3.BodyFromWheels(kin3.WheelSpeeds(b)).v;
      sum += kin4.BodyFromWheels(kin4.WheelSpeeds(b)).w;
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(NoAllocation, PoseControllerUpdateInEveryMode) {
  Trajectory traj;
  for (int k = 0; k < 300; ++k) {
    traj.poses.push_back({0.04 * k, 0.3 * std::sin(0.05 * k), WrapAngle(0.03 * k)});
  }
  for (FeedForwardMode mode : {FeedForwardMode::kFull, FeedForwardMode::kVelocity,
                               FeedForwardMode::kNone, FeedForwardMode::kPaper}) {
    for (int m : {3, 24, kMaxWindow}) {
      PoseControllerParams p;
      p.v = {1.0, 0.12, 5.4, 0.07};
      p.vn = {1.0, 0.11, 4.7, 0.05};
      p.w = {1.0, 0.09, 4.1, 0.01};
      p.feedforward = mode;
      p.window = m;
      p.derivative_filter_tau = 0.01;
      p.kinematics = OmniKinematicsParams::Omni3(0.191367, 0.098566);
      PoseController pc(p);
      pc.Start(traj, 0.0, 1.3);
      double sum = 0.0;
      const long n = AllocationsIn([&] {
        for (int k = 0; k < 400; ++k) {  // runs past the end of the trajectory too
          const PoseControlCommand c = pc.Update({0.03 * k, 0.0, 0.01 * k}, 0.04 * k);
          sum += c.body.v + c.wheel_speeds[0];
        }
        pc.Reset();
      });
      EXPECT_EQ(n, 0) << ToString(mode) << " M = " << m;
      EXPECT_TRUE(std::isfinite(sum));
    }
  }
}

TEST(NoAllocation, RestartingWithANoLongerTrajectory) {
  // Start is not per tick, but re-loading a trajectory that fits the buffer does not allocate.
  Trajectory traj;
  for (int k = 0; k < 100; ++k) traj.poses.push_back({0.04 * k, 0.0, 0.0});
  PoseControllerParams p;
  p.kinematics = OmniKinematicsParams::Omni3(0.191367, 0.098566);
  PoseController pc(p);
  pc.Start(traj, 0.0);
  EXPECT_EQ(AllocationsIn([&] { pc.Start(traj, 1.0, 0.5); }), 0);
  // ... while a longer one does, which the counter must see.
  traj.poses.resize(1000);
  EXPECT_GE(AllocationsIn([&] { pc.Start(traj, 1.0, 0.5); }), 1);
}

TEST(NoAllocation, CounterSeesEigenAllocationsInsideTheLibrary) {
  // Constructing a differentiator builds its pseudo-inverse with dynamic Eigen matrices inside
  // omnitune_control: proof that allocations made in the library's code are counted.
  if (!OMNITUNE_COUNT_MALLOC) GTEST_SKIP() << "malloc is not interposed in this build";
  volatile int window = 0;
  EXPECT_GE(AllocationsIn([&] { window = WindowDifferentiator(10).window(); }), 1);
  EXPECT_EQ(window, 10);
}

TEST(NoAllocation, WindowDifferentiatorCompute) {
  std::vector<Pose> poses;
  for (int k = 0; k < 50; ++k) poses.push_back({0.01 * k * k, 0.02 * k, WrapAngle(0.2 * k)});
  for (WindowEstimator est : {WindowEstimator::kQuadratic, WindowEstimator::kPaper}) {
    const WindowDifferentiator diff(kMaxWindow, est);
    double sum = 0.0;
    const long n = AllocationsIn([&] {
      for (int k = 0; k < 60; ++k) sum += diff.Compute(poses.data(), 50, k, 0.5).velocity[0];
    });
    EXPECT_EQ(n, 0);
    EXPECT_TRUE(std::isfinite(sum));
  }
}

}  // namespace
}  // namespace omnitune::control

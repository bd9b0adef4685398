// Step segmentation of input channels.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "omnitune/ident/step_segment.h"

namespace omnitune::ident {
namespace {

struct Signal {
  std::vector<double> t, u;
};

// Levels held for the given number of samples each, 100 Hz.
Signal Staircase(const std::vector<std::pair<double, int>>& levels) {
  Signal s;
  for (const auto& [level, samples] : levels) {
    for (int i = 0; i < samples; ++i) {
      s.t.push_back(0.01 * static_cast<double>(s.t.size()));
      s.u.push_back(level);
    }
  }
  return s;
}

TEST(StepSegment, FindsEveryJumpAndMarksZeroSteps) {
  Signal s = Staircase({{0.0, 100}, {2.0, 200}, {3.5, 200}, {1.0, 150}, {0.0, 100}});
  // Ripple (battery voltage) and single-sample spikes are not steps.
  for (std::size_t k = 0; k < s.u.size(); ++k) s.u[k] += 0.02 * std::sin(0.3 * static_cast<double>(k));
  s.u[150] += 1.0;
  s.u[420] -= 0.8;
  const SegmentationResult r = FindSteps(s.t, s.u);
  ASSERT_EQ(r.segments.size(), 4u);
  const std::size_t begins[] = {100, 300, 500, 650};
  const char* reasons[] = {"step from zero", "", "", "step to zero"};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(r.segments[i].begin, begins[i]) << i;
    EXPECT_EQ(r.segments[i].reason, reasons[i]) << i;
    EXPECT_EQ(r.segments[i].valid, std::string(reasons[i]).empty()) << i;
  }
  EXPECT_EQ(r.segments[1].end, 500u);
  EXPECT_NEAR(r.segments[1].u_before, 2.0, 0.03);
  EXPECT_NEAR(r.segments[1].u_after, 3.5, 0.03);
  EXPECT_NEAR(r.segments[1].t_step, 3.0, 1e-12);
  EXPECT_NEAR(r.segments[1].t_end, 5.0, 1e-12);  // the time of the next change
  EXPECT_NEAR(r.segments[3].t_end, s.t.back(), 1e-12);
}

TEST(StepSegment, ImperfectStepStartsAtItsFirstSample) {
  Signal s = Staircase({{1.0, 100}, {3.0, 200}});
  s.u[100] = 1.4;  // a ramp over three samples
  s.u[101] = 2.2;
  s.u[102] = 2.8;
  const SegmentationResult r = FindSteps(s.t, s.u);
  ASSERT_EQ(r.segments.size(), 1u);
  EXPECT_EQ(r.segments[0].begin, 100u);
  EXPECT_NEAR(r.segments[0].u_after, 3.0, 1e-12);
  EXPECT_TRUE(r.segments[0].valid);
}

TEST(StepSegment, NoStepAndTooShortAndSaturated) {
  const Signal flat = Staircase({{2.0, 300}});
  EXPECT_TRUE(FindSteps(flat.t, flat.u).segments.empty());
  const Signal tiny = Staircase({{2.0, 100}, {3.0, 10}, {2.5, 100}});
  const auto r = FindSteps(tiny.t, tiny.u);
  ASSERT_EQ(r.segments.size(), 2u);
  EXPECT_NE(r.segments[0].reason.find("too short"), std::string::npos) << r.segments[0].reason;
  SegmentOptions o;
  o.input_limit = 2.9;
  const auto sat = FindSteps(tiny.t, tiny.u, o);
  EXPECT_NE(sat.segments[0].reason.find("saturated"), std::string::npos) << sat.segments[0].reason;
}

// A logger that stalled for 1000 s inside a step: the step is not fitted, and the reason says
// where the gap is; a gap in another level does not touch this step.
TEST(StepSegment, AGapInsideAStepIsNamedAndTheStepNotFitted) {
  Signal s = Staircase({{1.0, 100}, {3.0, 200}, {2.0, 200}});
  for (std::size_t k = 150; k < s.t.size(); ++k) s.t[k] += 1000.0;  // a 1000 s gap after t = 1.49 s
  const SegmentationResult r = FindSteps(s.t, s.u);
  ASSERT_EQ(r.segments.size(), 2u);
  EXPECT_FALSE(r.segments[0].valid);
  EXPECT_NE(r.segments[0].reason.find("a gap of 1000 s in the log at t = 1.49 s"), std::string::npos)
      << r.segments[0].reason;
  EXPECT_NE(r.segments[0].reason.find("median sample period 0.01 s"), std::string::npos) << r.segments[0].reason;
  EXPECT_TRUE(r.segments[1].valid) << r.segments[1].reason;
  // Two missed samples are not a gap; max_gap_factor = 0 accepts any.
  Signal missed = Staircase({{1.0, 100}, {3.0, 200}});
  for (std::size_t k = 150; k < missed.t.size(); ++k) missed.t[k] += 0.02;
  EXPECT_TRUE(FindSteps(missed.t, missed.u).segments.at(0).valid);
  SegmentOptions any;
  any.max_gap_factor = 0.0;
  EXPECT_TRUE(FindSteps(s.t, s.u, any).segments.at(0).valid);
  any.max_gap_factor = 0.5;
  EXPECT_THROW((void)FindSteps(s.t, s.u, any), std::invalid_argument);
}

TEST(StepSegment, NegativeLevels) {
  const Signal s = Staircase({{-1.0, 100}, {-2.5, 100}, {-1.0, 100}});
  const auto r = FindSteps(s.t, s.u);
  ASSERT_EQ(r.segments.size(), 2u);
  EXPECT_TRUE(r.segments[0].valid);
  EXPECT_DOUBLE_EQ(r.segments[0].u_before, -1.0);
  EXPECT_DOUBLE_EQ(r.segments[0].u_after, -2.5);
}

TEST(StepSegment, BadOptionsThrowWithTheField) {
  SegmentOptions o;
  o.jump_fraction = 1.5;
  const Signal s = Staircase({{0.0, 10}});
  try {
    (void)FindSteps(s.t, s.u, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("SegmentOptions.jump_fraction"), std::string::npos);
  }
  EXPECT_THROW((void)FindSteps({0.0, 0.01}, {1.0}), std::invalid_argument);
}

TEST(RobustLevels, ClusterLevelFindsTheTrueClusterUnderDoubling) {
  // A third doubled, a few zeros, 1.5x mixtures (one of two wheels doubled): the 1x cluster.
  std::vector<double> v;
  for (int i = 0; i < 60; ++i) v.push_back(0.75 + 0.01 * ((i % 7) - 3));
  for (int i = 0; i < 30; ++i) v.push_back(1.5 + 0.02 * ((i % 5) - 2));
  for (int i = 0; i < 10; ++i) v.push_back(1.12);
  for (int i = 0; i < 3; ++i) v.push_back(0.0);
  const ClusterEstimate c = ClusterLevel(v);
  EXPECT_NEAR(c.level, 0.75, 0.01);
  EXPECT_GT(c.members, 50u);
  double mean = 0.0;
  for (double x : v) mean += x;
  EXPECT_GT(mean / static_cast<double>(v.size()), 0.95);  // the mean is 30 % high
  EXPECT_NEAR(RobustLevel({1.0, 1.01, 0.99, 1.0, 5.0, 6.0}), 1.0, 0.011);
  EXPECT_TRUE(std::isnan(RobustLevel({})));
}

}  // namespace
}  // namespace omnitune::ident

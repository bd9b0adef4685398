#pragma once
// Expectations shared by the command-line tests (tests/apps): shell quoting, the paper robot's
// description, and what a run on bad input must give.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstddef>
#include <string>
#include <vector>

#include "testing/test_util.h"

namespace omnitune::testing {

/// `s` in single quotes, for a path inside a RunCli command line.
inline std::string Quote(const std::string& s) { return "'" + s + "'"; }

inline bool Has(const std::string& text, const std::string& what) { return text.find(what) != std::string::npos; }

/// The description of the paper's robot shipped with the repository.
inline std::string PaperRobotFile() { return SourceDir() + "/plant/robots/5dpo-msl.yaml"; }

/// Longest error output accepted: one bounded line (common::kMaxMessageBytes) plus the prefix.
inline constexpr std::size_t kMaxErrBytes = 2200;

/// Bad input: exit 2, every fragment in stderr, a short stderr, and no internal error.
inline void ExpectBadInput(const CliResult& r, const std::vector<std::string>& fragments) {
  EXPECT_EQ(r.code, 2) << r.err.substr(0, 500);
  for (const auto& f : fragments) EXPECT_THAT(r.err, ::testing::HasSubstr(f));
  EXPECT_LT(r.err.size(), kMaxErrBytes) << r.err.substr(0, 300);
  EXPECT_THAT(r.err, ::testing::Not(::testing::HasSubstr("internal error")));
}

}  // namespace omnitune::testing

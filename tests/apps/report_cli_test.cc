// The pipeline's report: every figure it names exists as a readable PNG and is referenced from
// both report.md and report.html, and the HTML page shows every figure in a real headless
// Chromium (no network). One pipeline run (ideal plant, one trajectory, with a sweep) per test
// process: two tests, so CTest (a process per test) runs the pipeline twice.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>

#include "testing/test_util.h"

namespace omnitune::app {
namespace {

namespace fs = std::filesystem;
using ::omnitune::testing::ReadFile;
using ::omnitune::testing::RunCli;
using ::omnitune::testing::SourceDir;
using ::omnitune::testing::TempDir;
using ::testing::HasSubstr;
using ::testing::Not;

// Width and height of a PNG from its IHDR chunk; {0, 0} when the file is not a PNG.
std::pair<std::uint32_t, std::uint32_t> PngSize(const std::string& bytes) {
  static const std::string kSignature = "\x89PNG\r\n\x1a\n";
  if (bytes.size() < 24 || bytes.compare(0, 8, kSignature) != 0 || bytes.compare(12, 4, "IHDR") != 0) return {0, 0};
  const auto be32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(bytes[at + i]);
    return v;
  };
  return {be32(16), be32(20)};
}

class PipelineReport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    out_ = (dir_->path() / "out").string();
    const auto r = RunCli("pipeline '" + SourceDir() + "/datasets/sim-5dpo/dataset.yaml' -o '" + out_ +
                          "' --plant ideal --sweep --validate-args=--trajectory,square,--speeds,1.0");
    code_ = r.code;
    out_text_ = r.out;
    err_ = r.err;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override { ASSERT_EQ(code_, 0) << err_; }

  // The figures report.md names: ![caption](file).
  static std::vector<std::string> MarkdownFigures() {
    const std::string md = ReadFile(out_ + "/report.md");
    std::vector<std::string> files;
    const std::regex image(R"(!\[[^\]]*\]\(([^)]+)\))");
    for (auto it = std::sregex_iterator(md.begin(), md.end(), image); it != std::sregex_iterator(); ++it) {
      files.push_back((*it)[1].str());
    }
    return files;
  }

  static TempDir* dir_;
  static std::string out_;
  static int code_;
  static std::string out_text_;
  static std::string err_;
};

TempDir* PipelineReport::dir_ = nullptr;
std::string PipelineReport::out_;
int PipelineReport::code_ = -1;
std::string PipelineReport::out_text_;
std::string PipelineReport::err_;

TEST_F(PipelineReport, EveryFigureExistsIsAPngOfASensibleSizeAndIsInBothReports) {
  const std::vector<std::string> figures = MarkdownFigures();
  // ident overview pages, six dead-zone trials, the margins, one validation run, the sweep.
  EXPECT_GE(figures.size(), 11u);
  const std::string html = ReadFile(out_ + "/report.html");
  std::set<std::string> kinds;
  for (const auto& f : figures) {
    SCOPED_TRACE(f);
    const fs::path p = fs::path(out_) / f;
    ASSERT_TRUE(fs::is_regular_file(p));
    const std::string bytes = ReadFile(p.string());
    EXPECT_GT(bytes.size(), 10000u) << "a PNG with almost nothing drawn";
    const auto [w, h] = PngSize(bytes);
    EXPECT_GE(w, 800u);
    EXPECT_LE(w, 3000u);
    EXPECT_GE(h, 400u);
    EXPECT_LE(h, 2000u);
    // report.html embeds the same file (named in data-file) as a data URI.
    EXPECT_THAT(html, HasSubstr("data-file=\"" + f + "\""));
    kinds.insert(fs::path(f).stem().string().substr(0, 6));
  }
  for (const char* kind : {"overvi", "deadzo", "margin", "valida", "sweep_"}) EXPECT_EQ(kinds.count(kind), 1u) << kind;
  EXPECT_EQ(html.find("src=\"figures/"), std::string::npos) << "report.html must not depend on files beside it";
  EXPECT_THAT(html, HasSubstr("data:image/png;base64,"));
  // Interactive charts of the step fits, the validation paths and the e_h(M) curves (issue 41),
  // with their data and the script in the page itself (no file or network beside it).
  for (const char* panel : {"time after the step [s]", "x [m]", "window size M [points]"}) {
    EXPECT_THAT(html, HasSubstr("&quot;x_label&quot;:&quot;" + std::string(panel))) << panel;
  }
  EXPECT_THAT(html, HasSubstr("Interactive charts of report.html"));
  EXPECT_THAT(html, Not(HasSubstr("<script src=")));
  // What each figure shows, with units in the tables.
  const std::string md = ReadFile(out_ + "/report.md");
  EXPECT_THAT(md, HasSubstr("Nyquist"));
  EXPECT_THAT(md, HasSubstr("e_h(M)"));
  EXPECT_THAT(md, HasSubstr("| e_d,max [m] |"));
  EXPECT_THAT(md, HasSubstr("| tau [s] |"));
  EXPECT_THAT(md, HasSubstr("| wheel |"));
  // The controller as tables of gains and margins with units, the acceptance with its criterion,
  // the terms defined and the robot the runs were simulated on (issue 41).
  EXPECT_THAT(md, HasSubstr("| loop | gains | design |"));
  EXPECT_THAT(md, HasSubstr("V/(rad/s)"));
  EXPECT_THAT(md, HasSubstr("| GM [dB] | PM [deg] | DM [s] | Ms [-] |"));
  EXPECT_THAT(md, HasSubstr("Accepted: yes (every run finished with e_d,max <= 0.250 m)"));
  EXPECT_THAT(md, HasSubstr("| square, square-th, eight | the paper's trajectories: the square, the square with "
                            "heading changes"));
  EXPECT_THAT(md, HasSubstr("| e_h | tracking index:"));
  // The first screen answers "what are my gains, are they safe, how good is the tracking":
  // the summary (robot, data, verdict with its criterion, gains, margins, tracking) comes before
  // the definitions, and both before any figure.
  const std::size_t summary = md.find("## Summary"), gains = md.find("| loop | gains | design |"),
                    margins = md.find("| GM [dB] |"), tracking = md.find("### Tracking"),
                    definitions = md.find("## Definitions"), figure = md.find("![");
  EXPECT_LT(summary, gains);
  EXPECT_LT(gains, margins);
  EXPECT_LT(margins, tracking);
  EXPECT_LT(tracking, definitions);
  EXPECT_LT(definitions, figure);
  EXPECT_THAT(md, HasSubstr("| verdict | ACCEPTED: the margins pass (every loop stable with Ms <= 2"));
  EXPECT_THAT(md, HasSubstr("the tracking passes (every run finished with e_d,max <= 0.250 m, on the robot the dataset was simulated from)"));
  EXPECT_THAT(md, HasSubstr("| robot | 3 omni wheels at -60, 60, 180 deg (kinematics: omni3)"));
  EXPECT_THAT(md, HasSubstr("3 wheel-step logs, 3 body-step logs, 6 dead-zone staircase logs"));
  // The wheel model pools motions of different tau: the report says how far apart they are.
  EXPECT_THAT(md, HasSubstr("Per motion the mean wheel tau is v "));
  EXPECT_THAT(md, HasSubstr("simulated runs of the robot the dataset was simulated from"));
  EXPECT_THAT(md, HasSubstr("| square | 1.00 | 10 |"));  // speeds with their decimals
  // The terminal: no empty export headings, a "wrote" line per export, no temporary folder.
  EXPECT_THAT(out_text_, Not(HasSubstr("== export")));
  EXPECT_THAT(err_, HasSubstr("omni_controller.ros2.yaml (ros2)"));
  EXPECT_THAT(err_ + out_text_, Not(HasSubstr(".tmp")));
}

TEST_F(PipelineReport, EveryFigureLoadsInHeadlessChromium) {
  const char* chromium = "/usr/bin/chromium";
  if (!fs::exists(chromium)) GTEST_SKIP() << "Chromium not installed (" << chromium << "; scripts/setup installs it)";
  const TempDir profile;
  const std::string dom = (profile.path() / "dom.html").string();
  // No network: every request goes to a closed local port; the page needs none.
  const std::string cmd = std::string("timeout 120 ") + chromium +
                          " --headless --no-sandbox --disable-gpu --no-first-run --disable-extensions"
                          " --proxy-server=127.0.0.1:9 --user-data-dir='" + (profile.path() / "profile").string() +
                          "' --dump-dom 'file://" + out_ + "/report.html#selftest' >'" + dom + "' 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const std::string page = ReadFile(dom);
  const std::size_t figures = MarkdownFigures().size();
  EXPECT_THAT(page, HasSubstr("data-figures-loaded=\"all\""));
  EXPECT_THAT(page, HasSubstr("data-figures-count=\"" + std::to_string(figures) + "\""));
  // The interactive charts (issue 41): every panel drawn as SVG, and the first one answers a
  // hover (the nearest point's values in the tip) and a drag zoom (a narrower x range).
  const std::string html = ReadFile(out_ + "/report.html");
  std::size_t charts = 0;
  for (std::size_t at = html.find("<div class=\"chart\" data-height="); at != std::string::npos;
       at = html.find("<div class=\"chart\" data-height=", at + 1)) {
    ++charts;
  }
  EXPECT_GE(charts, 20u);
  EXPECT_THAT(page, HasSubstr("data-charts-count=\"" + std::to_string(charts) + "\""));
  EXPECT_THAT(page, HasSubstr("data-charts-rendered=\"all\""));
  EXPECT_THAT(page, HasSubstr("data-selftest=\"hover ok, zoom ok, tip time after the step [s] = "));
  std::size_t svgs = 0;
  for (std::size_t at = page.find("class=\"chart-svg\""); at != std::string::npos; at = page.find("class=\"chart-svg\"", at + 1)) {
    ++svgs;
  }
  EXPECT_EQ(svgs, charts);
  EXPECT_THAT(page, HasSubstr("<polyline"));
}

}  // namespace
}  // namespace omnitune::app

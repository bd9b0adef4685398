// From motor logs to firmware, run on simulated microcontrollers (issue 36): a four-motor robot
// of our own (motors of different gain and time constant behind a dead zone, logged as its ROS
// driver logs them) goes through `omnitune pipeline` to the firmware sources; they are compiled
// for an ATmega2560 (avr-gcc) and run in simavr, and for a Cortex-M4F (arm-none-eabi-gcc) and
// run in QEMU (mps2-an386), each closing the loops around the motors' identified models on the
// MCU (tests/firmware/pil_main.c). Every voltage the MCU computed is then recomputed on the host
// by control::WheelPi in double precision from the same reference and measured speed, and must
// agree within the arithmetic's tolerance. A missing toolchain or simulator skips, saying which.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

#include "omnitune/control/runtime_config.h"
#include "omnitune/control/wheel_pi.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/tuning/firmware.h"
#include "testing/motor_logs.h"
#include "testing/test_util.h"

namespace omnitune::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Float: one rounding per operation on values of a few volts, accumulated by the integral over
// 400 ticks. Q16.16: a quantum (1.5e-5) per product, and the integral's sum of them.
constexpr double kFloatTolerance = 2e-4;  // [V] (measured: 1.4e-5 V)
constexpr double kFixedTolerance = 5e-3;  // [V] (measured: 1.3e-3 V)
constexpr unsigned kTicks = 400;

struct ShellResult {
  int code = -1;
  std::string out;
};

ShellResult Shell(const std::string& command) {
  ShellResult r;
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

bool Have(const std::string& tool) { return Shell("command -v " + tool + " >/dev/null").code == 0; }

// The pipeline's output for the four-motor robot, made once for every test.
class FirmwareChain : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    const double a = 60.0;  // [pwm]
    WriteFile(*dir_ / "data/steps_batt-12.3.csv", MotorLog({0, a, 2 * a, 0, -a, -2 * a, 0}, 2.0, 7, true));
    std::vector<double> stairs;
    for (int p = 0; p <= 60; p += 6) stairs.push_back(p);
    stairs.push_back(0);
    WriteFile(*dir_ / "data/stairs_batt-12.3.csv", MotorLog(stairs, 1.0, 8, true));
    WriteFile(*dir_ / "data/rover4.yaml", ForeignManifest());
    pipeline_ = new CliResult(RunCli("-q pipeline " + Quoted(*dir_ / "data/rover4.yaml") + " -o " + Quoted(*dir_ / "out")));
  }
  static void TearDownTestSuite() {
    delete pipeline_;
    delete dir_;
  }

  static std::string Quoted(const std::string& s) { return "'" + s + "'"; }
  static std::string Out(const std::string& name) { return *dir_ / ("out/" + name); }

  // The firmware in `fw` (the pipeline's float sources, or a Q16.16 export), built with the
  // harness for `target` ("avr" or "arm") and run in its simulator; the lines it printed.
  static std::vector<std::string> RunOnTarget(const std::string& target, const std::string& fw, bool fixed) {
    const tuning::ControllerConfig c = tuning::ReadControllerConfig(Out("controller.yaml"), true);
    // The plant on the MCU: each motor's identified model, exactly discretised.
    std::ostringstream cfg;
    cfg.precision(9);
    cfg << "#define PIL_TICKS " << kTicks << "u\n";
    const double T = c.wheel_pi.period;
    std::string a = "static const float pil_a[OMNITUNE_MOTORS] = {", b = "static const float pil_b[OMNITUNE_MOTORS] = {",
                w = "static const float pil_w_max[OMNITUNE_MOTORS] = {";
    for (std::size_t m = 0; m < c.motor_pi.size(); ++m) {
      const double ad = std::exp(-T / c.motor_pi[m].tau);
      std::ostringstream x;
      x.precision(9);
      x << (m ? ", " : "") << ad << "f";
      a += x.str();
      x.str("");
      x << (m ? ", " : "") << c.motor_pi[m].K * (1.0 - ad) << "f";
      b += x.str();
      x.str("");
      // The largest reference: what 0.6 of the saturation drives the motor to.
      x << (m ? ", " : "") << 0.6 * c.motor_pi[m].K * c.wheel_pi.v_max << "f";
      w += x.str();
    }
    cfg << a << "};\n" << b << "};\n" << w << "};\n";
    const std::string build = *dir_ / ("build-" + target + (fixed ? "-q16" : ""));
    fs::create_directories(build);
    WriteFile(build + "/pil_config.h", cfg.str());
    const std::string src = SourceDir() + "/tests/firmware";
    const std::string sources = Quoted(src + "/pil_main.c") + " " + Quoted(fw + "/omnitune_wheel_loop.c");
    const std::string common = std::string(" -std=c99 -Wall -Wextra -Werror -pedantic") + (fixed ? " -DPIL_FIXED_POINT" : "") +
                               " -I" + Quoted(fw) + " -I" + Quoted(build) + " -I" + Quoted(src) + " ";
    const std::string elf = build + "/pil.elf";
    ShellResult compiled, ran;
    if (target == "avr") {
      compiled = Shell("avr-gcc -mmcu=atmega2560 -Os" + common + "-o " + Quoted(elf) + " " + sources + " " +
                       Quoted(src + "/pil_avr.c"));
      EXPECT_EQ(compiled.code, 0) << compiled.out;
      ran = Shell("timeout 120 simavr -m atmega2560 -f 16000000 " + Quoted(elf));
    } else {
      compiled = Shell("arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -O2 -ffreestanding "
                       "-nostdlib -T " + Quoted(src + "/cortex_m.ld") + common + "-o " + Quoted(elf) + " " + sources + " " +
                       Quoted(src + "/pil_cortex_m.c") + " -lgcc");
      EXPECT_EQ(compiled.code, 0) << compiled.out;
      ran = Shell("timeout 120 qemu-system-arm -M mps2-an386 -nographic -monitor none -serial none "
                  "-semihosting-config enable=on,target=native -kernel " + Quoted(elf));
    }
    EXPECT_EQ(ran.code, 0) << ran.out.substr(0, 2000);
    // simavr colours each UART line and shows its line break as '.'; QEMU prints the text as is.
    std::vector<std::string> lines;
    std::istringstream in(ran.out);
    std::string line;
    while (std::getline(in, line)) {
      std::string clean;
      for (std::size_t i = 0; i < line.size(); ++i) {
        if (line[i] == '\x1b') {
          while (i < line.size() && line[i] != 'm') ++i;
          continue;
        }
        clean += line[i];
      }
      if (!clean.empty() && clean.back() == '.') clean.pop_back();
      if (!clean.empty() && (std::isdigit(static_cast<unsigned char>(clean[0])) || clean.rfind("cycles", 0) == 0 ||
                             clean == "end")) {
        lines.push_back(clean);
      }
    }
    return lines;
  }

  // Replays the MCU's inputs through WheelPi (double) per motor; the largest voltage difference.
  static double WorstDifference(const std::vector<std::string>& lines, bool fixed, std::size_t* ticks) {
    const tuning::ControllerConfig c = tuning::ReadControllerConfig(Out("controller.yaml"), true);
    std::vector<control::WheelPi> loops;
    for (const tuning::FirmwareMotor& m : tuning::FirmwareMotors(c)) {
      control::WheelPiParams p = control::WheelPiParamsFrom(c);
      p.Kc = m.Kc;
      p.Ti = m.Ti;
      loops.emplace_back(p);
    }
    const auto decode = [fixed](const std::string& hex) {
      const auto bits = static_cast<std::uint32_t>(std::stoul(hex, nullptr, 16));
      if (fixed) return static_cast<double>(static_cast<std::int32_t>(bits)) / 65536.0;
      float f = 0.0f;
      std::memcpy(&f, &bits, sizeof f);
      return static_cast<double>(f);
    };
    double worst = 0.0;
    *ticks = 0;
    for (const std::string& line : lines) {
      if (!std::isdigit(static_cast<unsigned char>(line[0]))) continue;
      std::istringstream in(line);
      std::size_t k = 0;
      in >> k;
      for (auto& loop : loops) {
        std::string r, y, v;
        in >> r >> y >> v;
        const double expected = loop.Update(decode(r), decode(y)).voltage;
        worst = std::max(worst, std::abs(expected - decode(v)));
      }
      ++*ticks;
    }
    return worst;
  }

  static std::string Skip(const std::vector<std::string>& tools) {
    for (const std::string& t : tools) {
      if (!Have(t)) return t + " not found (scripts/setup installs gcc-avr avr-libc simavr gcc-arm-none-eabi "
                                "libnewlib-arm-none-eabi qemu-system-arm)";
    }
    return "";
  }

  void Verify(const std::string& target, bool fixed, const std::string& label);

  static TempDir* dir_;
  static CliResult* pipeline_;
};

TempDir* FirmwareChain::dir_ = nullptr;
CliResult* FirmwareChain::pipeline_ = nullptr;

// The motor logs alone go through the pipeline: per-motor gains (the motors differ by more than
// their uncertainty), the controller of the motors alone (no geometry), the firmware sources.
TEST_F(FirmwareChain, PipelineOnMotorLogsWritesPerMotorFirmware) {
  ASSERT_EQ(pipeline_->code, 0) << pipeline_->err;
  EXPECT_TRUE(fs::exists(Out("firmware/omnitune_wheel_loop.h")));
  EXPECT_TRUE(fs::exists(Out("firmware/omnitune_wheel_loop.c")));
  EXPECT_TRUE(fs::exists(Out("report.md")));
  EXPECT_FALSE(fs::exists(Out("validation.json")));
  const tuning::ControllerConfig c = tuning::ReadControllerConfig(Out("controller.yaml"), true);
  EXPECT_EQ(c.robot.kinematics, control::kMotorsOnly);
  ASSERT_EQ(c.motor_pi.size(), 4u);
  for (std::size_t m = 0; m < 4; ++m) {
    EXPECT_NEAR(c.motor_pi[m].K, kGain[m], 0.05 * kGain[m]) << m;
    EXPECT_NEAR(c.motor_pi[m].tau, kTau[m], 0.25 * kTau[m]) << m;
  }
  EXPECT_THAT(ReadFile(Out("report.md")), HasSubstr("Wheel loops for the firmware"));
  // The saturation is the supply voltage the logs give (vbatt, from the file names).
  EXPECT_DOUBLE_EQ(c.wheel_pi.v_max, kVbatt);
}

// Margins that fail name the closed-loop speed that would pass, and that value passes.
TEST_F(FirmwareChain, FailingWheelMarginsNameTheSpeedUpThatPasses) {
  ASSERT_EQ(pipeline_->code, 0) << pipeline_->err;
  const CliResult fast = RunCli("tune --models " + Quoted(Out("models.json")) + " --pi-speedup 6 -o " +
                                Quoted(*dir_ / "fast.yaml"));
  EXPECT_EQ(fast.code, 1) << fast.err;
  EXPECT_THAT(fast.err, HasSubstr("wheel PI loop of w2"));
  const std::string key = "the wheel loops pass with --pi-speedup ";
  const std::size_t at = fast.err.find(key);
  ASSERT_NE(at, std::string::npos) << fast.err;
  const std::string value = fast.err.substr(at + key.size(), fast.err.find(' ', at + key.size()) - at - key.size());
  EXPECT_LT(std::stod(value), 6.0);
  const CliResult slow = RunCli("-q tune --models " + Quoted(Out("models.json")) + " --pi-speedup " + value + " -o " +
                                Quoted(*dir_ / "slow.yaml"));
  EXPECT_EQ(slow.code, 0) << slow.err;
}

// The firmware on one target against WheelPi: float (the pipeline's sources) or Q16.16 (an
// export with --fixed-point), every voltage within the arithmetic's tolerance; the figures on stdout.
void FirmwareChain::Verify(const std::string& target, bool fixed, const std::string& label) {
  ASSERT_EQ(pipeline_->code, 0) << pipeline_->err;
  const std::vector<std::string> tools = target == "avr" ? std::vector<std::string>{"avr-gcc", "simavr"}
                                                         : std::vector<std::string>{"arm-none-eabi-gcc", "qemu-system-arm"};
  if (const std::string why = Skip(tools); !why.empty()) GTEST_SKIP() << why;
  std::string fw = Out("firmware");
  if (fixed) {
    fw = *dir_ / ("fw-q16-" + target);
    const CliResult e = RunCli("-q export --controller " + Quoted(Out("controller.yaml")) +
                               " --format firmware --fixed-point -o " + Quoted(fw));
    ASSERT_EQ(e.code, 0) << e.err;
    EXPECT_THAT(ReadFile(fw + "/omnitune_wheel_loop.h"), HasSubstr("Q16.16"));
  }
  const std::vector<std::string> lines = RunOnTarget(target, fw, fixed);
  ASSERT_GE(lines.size(), 2u);
  EXPECT_EQ(lines.back(), "end");
  std::size_t ticks = 0;
  const double worst = WorstDifference(lines, fixed, &ticks);
  EXPECT_EQ(ticks, kTicks);
  EXPECT_LT(worst, fixed ? kFixedTolerance : kFloatTolerance);
  std::cout << "[ " << label << " ] worst |V_mcu - V_WheelPi| = " << worst << " V over " << ticks << " ticks; "
            << lines[lines.size() - 2] << " (worst, mean per tick of 4 motors; 0 where the simulator counts none)\n";
}

TEST_F(FirmwareChain, simavr_ATmega2560_FloatLoopsMatchWheelPi) { Verify("avr", false, "simavr ATmega2560 float"); }

TEST_F(FirmwareChain, simavr_ATmega2560_FixedPointLoopsMatchWheelPi) { Verify("avr", true, "simavr ATmega2560 Q16.16"); }

TEST_F(FirmwareChain, qemu_CortexM4F_FloatLoopsMatchWheelPi) { Verify("arm", false, "qemu Cortex-M4F float"); }

TEST_F(FirmwareChain, qemu_CortexM4F_FixedPointLoopsMatchWheelPi) { Verify("arm", true, "qemu Cortex-M4F Q16.16"); }

// Bad input: gains that Q16.16 cannot hold are exit 2 naming the gain and the bound; a motor
// list that does not match the robot's motors is exit 2 naming the key.
TEST_F(FirmwareChain, FixedPointOverflowAndMotorCountAreRefused) {
  ASSERT_EQ(pipeline_->code, 0) << pipeline_->err;
  std::string yaml = ReadFile(Out("controller.yaml"));
  const std::size_t at = yaml.find("Kc: ", yaml.find("motor_pi:"));
  ASSERT_NE(at, std::string::npos);
  const std::size_t end = yaml.find(',', at);
  yaml.replace(at, end - at, "Kc: 900.0");
  WriteFile(*dir_ / "big.yaml", yaml);
  CliResult r = RunCli("export --controller " + Quoted(*dir_ / "big.yaml") + " --format firmware --fixed-point --force -o " +
                       Quoted(*dir_ / "fw-big"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("--fixed-point: Kc x the speed error bound of w1"));
  EXPECT_THAT(r.err, HasSubstr("expected at most 32767 in Q16.16"));
  EXPECT_FALSE(fs::exists(*dir_ / "fw-big"));

  yaml = ReadFile(Out("controller.yaml"));
  yaml.replace(yaml.find("motors: 4"), 9, "motors: 3");
  WriteFile(*dir_ / "three.yaml", yaml);
  r = RunCli("export --controller " + Quoted(*dir_ / "three.yaml") + " --format firmware -o " + Quoted(*dir_ / "fw-3"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("motor_pi: found 4 motors, expected 3"));
}

}  // namespace
}  // namespace omnitune::testing

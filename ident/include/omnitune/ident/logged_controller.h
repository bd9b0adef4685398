#pragma once
/// The controller a recorded trajectory run was made with, as the 5DPO trajectory logger writes
/// it in the header of every run (read preset `5dpo-trajectory-log`): the pose-loop rate
/// (`Tctrl:` [Hz]), per axis v, vn, w the body model (`kp:` K, `tau:` [s]) and the PD gains
/// (`kc:` [1/s], `td:` [s]), and the reference file with its future window (`Filename:,Nfuture:`
/// and the line after it: path, M). The wheel PI is not in it.

#include <array>
#include <optional>
#include <string>

namespace omnitune::ident {

struct LoggedController {
  double pose_rate = 0.0;  ///< Tctrl [Hz]
  std::array<double, 3> K{}, tau{}, Kc{}, Td{};  ///< per axis v, vn, w
  int future_points = 0;   ///< Nfuture: the window M [points]
  std::string reference_file;
};

/// Reads the header of one log; std::nullopt when the file has none (its first line is not
/// `Tctrl:`). Throws std::invalid_argument "file:line: key: found ..., expected ..." for a header
/// that is there but incomplete or not numeric.
[[nodiscard]] std::optional<LoggedController> ReadLoggedController(const std::string& path);

}  // namespace omnitune::ident

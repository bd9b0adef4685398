#pragma once
/// Step segmentation of an input channel: levels held, jumps between them, one segment per step.
///
/// The input u is read as a sequence of held levels. A running median (width 2 h + 1, h =
/// `ripple_samples`) removes short spikes, then a jump is a departure of the filtered input
/// from the current level by more than
///
///   threshold = max(jump_min, jump_fraction * (max u - min u))            [input unit]
///
/// A level is the running mean of the filtered input since it settled (so slow ripple and drift
/// below the threshold never start a step); a jump that takes several samples (an imperfect
/// step) belongs to the level it leads to. Every jump starts a segment that runs until the next
/// jump (or the end of the log). The paper used steps between two non-zero levels (Sections 3
/// and 4 of Sousa et al.); steps from or to zero, saturated and too short segments are kept but
/// marked not valid with a reason.

#include <cstddef>
#include <string>
#include <vector>

namespace omnitune::ident {

struct SegmentOptions {
  /// Fraction of the input's range a change must exceed to be a jump, in (0, 1).
  double jump_fraction = 0.05;
  /// Smallest jump [input unit], >= 0 (0: only the fraction applies).
  double jump_min = 0.0;
  /// Spikes up to this many samples are ripple, not steps, in [0, 50].
  int ripple_samples = 2;
  /// A level with |u| below this fraction of max |u| counts as zero, in [0, 1).
  double zero_fraction = 0.02;
  /// |u| at or above this is saturated [input unit]; 0 disables the check.
  double input_limit = 0.0;
  /// Fewest samples a segment needs to be fitted, >= 5.
  std::size_t min_samples = 20;
  /// A segment with a time step longer than this many times its median sample period (a
  /// logger that stalled, a log glued from two) is not fitted; > 1, or 0 to accept any gap.
  double max_gap_factor = 10.0;

  /// Throws std::invalid_argument naming the field, its value and the constraint.
  void Validate() const;
};

/// One step: samples [begin, end) of the log, the jump at `begin`.
struct StepSegment {
  std::size_t begin = 0;     ///< index of the first sample at the new level (the jump)
  std::size_t end = 0;       ///< one past the last sample (the next jump, or the log's end)
  std::size_t level_begin = 0;  ///< first sample of the level before the jump
  double t_step = 0.0;       ///< time of the jump [s], in the log's time base
  double t_end = 0.0;        ///< time of the next change (or of the last sample) [s]
  double u_before = 0.0;     ///< input level before the jump [input unit]
  double u_after = 0.0;      ///< input level after the jump [input unit]
  bool valid = true;         ///< false: not a step the fit should use (see reason)
  std::string reason;        ///< why not valid ("" when valid)
};

struct SegmentationResult {
  std::vector<StepSegment> segments;  ///< in time order
  double threshold = 0.0;             ///< the jump threshold used [input unit]
  std::size_t levels = 0;             ///< number of held levels found (segments + 1, or 0)
};

/// Finds the steps of `u` sampled at `t` (equal lengths, t strictly increasing).
/// An input without any jump gives no segments (not an error).
[[nodiscard]] SegmentationResult FindSteps(const std::vector<double>& t,
                                           const std::vector<double>& u,
                                           const SegmentOptions& options = {});

/// Robust location of a sample with up to about half of it outlying on either side: the
/// centre of the shortest half, refined once more within it (half-sample mode). Returns NaN
/// when empty. Used for output levels of logs with dropped and doubled encoder samples,
/// where a mean (and even a median) is pulled towards the outliers.
[[nodiscard]] double RobustLevel(std::vector<double> values);

/// A cluster of a sample: its level, deviation and size.
struct ClusterEstimate {
  double level = 0.0;       ///< median of the members
  double sigma = 0.0;       ///< robust deviation of the members (0 for fewer than two)
  std::size_t members = 0;  ///< values within the cluster's window
};

/// Level of the true cluster of encoder-derived speeds, whose glitches are multiples of the
/// true value (0, 2x, 3x and, through the body kinematics, mixtures such as 1.5x): of the
/// clusters at least 60 % as dense as the densest (density: values within +/- relative_width
/// |v| + 1 % of max |v|), the one nearest zero. NaN level when empty.
[[nodiscard]] ClusterEstimate ClusterLevel(std::vector<double> values, double relative_width = 0.08);

/// Robust spread of a sample around its mode: half the length of the shortest half divided by
/// 0.6745 (the standard deviation for Gaussian data). 0 when fewer than two values.
[[nodiscard]] double RobustScale(std::vector<double> values);

}  // namespace omnitune::ident

#pragma once
/// Golden-section search for the minimum of a unimodal function of one variable: the one
/// implementation every module uses (the step fit's interval profiles, the margins' peak search).

#include <cmath>

namespace omnitune::common {

/// The golden ratio's conjugate, (sqrt(5) - 1) / 2.
inline constexpr double kGoldenRatioConjugate = 0.6180339887498949;

struct GoldenSectionOptions {
  /// Largest number of bracket reductions (each evaluates f once).
  int max_iterations = 200;
  /// Stop when the bracket is narrower than relative_tolerance * its upper end (0: never).
  double relative_tolerance = 0.0;
  /// On a tie f(c) == f(d), keep the left part of the bracket (true) or the right part (false).
  bool ties_keep_left = true;
};

/// The final bracket [a, b] and its two interior points c < d with their values.
struct GoldenSectionResult {
  double a = 0.0, b = 0.0;
  double c = 0.0, d = 0.0;
  double fc = 0.0, fd = 0.0;
  /// The interior point with the smaller value (c on a tie) and that value.
  [[nodiscard]] double arg_min() const noexcept { return fd < fc ? d : c; }
  [[nodiscard]] double min() const noexcept { return fd < fc ? fd : fc; }
  [[nodiscard]] double centre() const noexcept { return 0.5 * (a + b); }
};

/// Shrinks [lo, hi] around the minimum of f (f unimodal there), hi > lo.
template <typename F>
[[nodiscard]] GoldenSectionResult GoldenSectionMinimise(F&& f, double lo, double hi,
                                                        const GoldenSectionOptions& options = {}) {
  const double g = kGoldenRatioConjugate;
  GoldenSectionResult r;
  r.a = lo;
  r.b = hi;
  r.c = r.b - g * (r.b - r.a);
  r.d = r.a + g * (r.b - r.a);
  r.fc = f(r.c);
  r.fd = f(r.d);
  for (int i = 0; i < options.max_iterations; ++i) {
    if (options.relative_tolerance > 0.0 && !(r.b - r.a > options.relative_tolerance * r.b)) break;
    const bool left = options.ties_keep_left ? r.fc <= r.fd : r.fc < r.fd;
    if (left) {
      r.b = r.d;
      r.d = r.c;
      r.fd = r.fc;
      r.c = r.b - g * (r.b - r.a);
      r.fc = f(r.c);
    } else {
      r.a = r.c;
      r.c = r.d;
      r.fc = r.fd;
      r.d = r.a + g * (r.b - r.a);
      r.fd = f(r.d);
    }
  }
  return r;
}

}  // namespace omnitune::common

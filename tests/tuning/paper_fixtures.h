#pragma once
// Hand-written ident / deadzone outputs (the formats of docs/ident.md and docs/deadzone.md) with the paper's numbers:
// wheel model = Table 1 mean (NOTES.md), spread = Table 1 min/max; body medians and spread =
// Table 3 (the extracted text lacks tau's minimum for w: 0.0500 here is illustrative);
// V0 / Vd = 0.8 x min(Table 2 medians) and 0.6 reduction.

#include <string>

namespace omnitune::testing {

// The controller of the interface contract's example: the paper's Table 1-3 models, eq. 5-8 gains and the
// Table 2 compensation, as rounded there.
inline const char* kPaperControllerYaml = R"(format: omnitune-controller/1
robot: {kinematics: omni3, wheel_distance: 0.191367, wheel_diameter: 0.098566, wheel_signs: [-1, -1, -1]}
wheel_pi:   {K: 2.7374, tau: 0.2087, L: 0.0, tau_cl: 0.1392, Kc: 0.5480, Ti: 0.2087, period: 0.01, v_max: 24.0}
dead_zone:  {V0: 1.3030, Vd: 0.5212}
pose:
  period: 0.04
  settling_time: 0.7
  v:  {K: 1.0, tau: 0.1212, Kc: 5.4176, Td: 0.0745}
  vn: {K: 1.0, tau: 0.1057, Kc: 4.7225, Td: 0.0473}
  w:  {K: 1.0, tau: 0.0908, Kc: 4.0598, Td: 0.0128}
feedforward: {mode: full, time_window: 0.40}   # full | velocity | none | paper
)";

inline const char* kPaperModelsJson = R"({ "format": "omnitune-models/1",
  "segments": [],
  "statistics": {
    "wheel": { "all": { "K": {"n": 37, "mean": 2.7374, "std": 0.15, "median": 2.73, "min": 2.4270, "max": 3.0285},
                        "tau": {"n": 37, "mean": 0.208736, "std": 0.07, "median": 0.23, "min": 0.0928, "max": 0.3067},
                        "L": {"n": 37, "mean": 0, "std": 0, "median": 0, "min": 0, "max": 0} } },
    "body": { "v": { "K": {"n": 10, "mean": 1.0231, "std": 0.0215, "median": 1.019650, "min": 0.9917, "max": 1.0625},
                     "tau": {"n": 10, "mean": 0.1148, "std": 0.0303, "median": 0.121203, "min": 0.0447, "max": 0.1646} },
              "vn": { "K": {"n": 10, "mean": 1.0251, "std": 0.0184, "median": 1.031418, "min": 0.9821, "max": 1.0435},
                      "tau": {"n": 10, "mean": 0.1044, "std": 0.0317, "median": 0.105652, "min": 0.0411, "max": 0.1448} },
              "w": { "K": {"n": 10, "mean": 0.9804, "std": 0.0118, "median": 0.978735, "min": 0.9632, "max": 1.0055},
                     "tau": {"n": 10, "mean": 0.0873, "std": 0.0180, "median": 0.090826, "min": 0.0500, "max": 0.1096} } } },
  "model": { "wheel": { "K": 2.737442, "tau": 0.208736, "L": 0.0 },
             "body": { "v": {"K": 1.019650, "tau": 0.121203, "L": 0.0},
                       "vn": {"K": 1.031418, "tau": 0.105652, "L": 0.0},
                       "w": {"K": 0.978735, "tau": 0.090826, "L": 0.0} } },
  "robot": {"kinematics": "omni3", "wheel_distance": 0.191367, "wheel_diameter": 0.098566, "wheel_signs": [-1, -1, -1]} }
)";

// 0.8 x 1.6288 = 1.30304 V; 1.30304 x (1 - 0.6) = 0.521216 V.
inline const char* kPaperDeadzoneJson = R"({ "format": "omnitune-deadzone/1", "trials": [],
  "statistics": { "v": {"n": 5, "mean": 3.52, "std": 0.1, "median": 3.5162, "min": 3.3, "max": 3.7},
                  "vn": {"n": 5, "mean": 3.50, "std": 0.1, "median": 3.5010, "min": 3.3, "max": 3.7},
                  "w": {"n": 5, "mean": 1.63, "std": 0.1, "median": 1.6288, "min": 1.5, "max": 1.7} },
  "compensation": { "V0": 1.30304, "Vd": 0.521216, "v0_ratio": 0.8, "reduction": 0.6, "from_motion": "w" } }
)";

/// `text` with the first occurrence of `from` replaced by `to`.
inline std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

}  // namespace omnitune::testing

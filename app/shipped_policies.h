#pragma once
// The weight files shipped in assets/policies/, in the order the report and the studio
// list them. One list, so a newly shipped policy appears in both.

#include <array>

namespace mrta::app {

struct ShippedPolicy {
  const char* role;         ///< the file's base name: role + ".bin", role + ".metrics.jsonl"
  const char* label;        ///< short, for the report's tables and figures
  const char* description;  ///< longer, for the studio's policy list
};

inline constexpr std::array<ShippedPolicy, 5> kShippedPolicies{{
    {"cam", "CAM", "CAM (shipped)"},
    {"am", "AM", "AM (shipped)"},
    {"cam-pooled", "CAM-pooled", "CAM pooled, any fleet (shipped)"},
    {"am-pooled", "AM-pooled", "AM pooled, any fleet (shipped)"},
    {"cam-live", "CAM-live", "CAM live, for live missions (shipped)"},
}};

}  // namespace mrta::app

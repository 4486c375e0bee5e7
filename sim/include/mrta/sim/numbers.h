// The one strict reading of whole numbers from text, for every option and key=value file
// of the project (the CLI's integer options, --generate, policy specs, training
// configurations, recipes): decimal digits only (a '-' first where negatives are
// allowed), the whole text, within the given range. No exponents, hex, leading '+' or
// whitespace, and nothing saturates: "99999999999999999999" is out of range, not 2^64 - 1.
#pragma once

#include <charconv>
#include <cstdint>
#include <string>

namespace mrta::sim {

/// "" and `*out` set if `text` is a whole number in [lo, hi], else the problem, e.g.
/// "'1e3' is not a whole number" or "-1 is out of range 0..100".
inline std::string ParseWholeNumber(const std::string& text, int64_t lo, int64_t hi, int64_t* out) {
  const std::string range = std::to_string(lo) + ".." + std::to_string(hi);
  const bool negative = !text.empty() && text[0] == '-';
  if (text.size() == (negative ? 1u : 0u) || text.find_first_not_of("0123456789", negative ? 1 : 0) != std::string::npos) {
    return "'" + text + "' is not a whole number" + (lo < 0 ? "" : " (decimal digits)");
  }
  int64_t v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || v < lo || v > hi) {
    return text + " is out of range " + range;
  }
  *out = v;
  return "";
}

/// The same for unsigned 64-bit numbers (seeds) in [0, hi].
inline std::string ParseWholeNumber(const std::string& text, uint64_t hi, uint64_t* out) {
  const std::string range = "0.." + std::to_string(hi);
  if (!text.empty() && text[0] == '-' && text.size() > 1 && text.find_first_not_of("0123456789", 1) == std::string::npos) {
    return text + " is negative; expected a whole number in " + range;
  }
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) {
    return "'" + text + "' is not a whole number (decimal digits)";
  }
  uint64_t v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || v > hi) return text + " is out of range " + range;
  *out = v;
  return "";
}

}  // namespace mrta::sim

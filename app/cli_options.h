// The checks every command-line option of `mrta` and `mrta-studio` goes through: one
// strict reading of numbers (CLI11 alone lets "-1" and 99999999999999999999 become
// 2^64 - 1 for an unsigned option, takes 0x10 and 010 as integers, and lets NaN through
// its ranges), ranges printed readably, and file names that may not be empty.
#pragma once

#include <CLI/CLI.hpp>

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "mrta/sim/files.h"
#include "mrta/sim/numbers.h"

namespace mrta::app {

/// A bound for messages: whole numbers in full up to 1e15, others as %g ("1e+308").
inline std::string FormatBound(double v) {
  char buf[40];
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (v == std::floor(v) && std::fabs(v) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
  } else {
    std::snprintf(buf, sizeof buf, "%g", v);
  }
  return buf;
}

/// Reads all of `text` as a finite number (strtod's syntax); false for anything else.
inline bool ParseFinite(const std::string& text, double* out) {
  if (text.empty() || std::isspace(static_cast<unsigned char>(text[0]))) return false;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (*end != '\0' || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

/// Why `text` is not a whole number within the 64-bit range of its sign ("" if it is):
/// sim::ParseWholeNumber, the project's one strict reading.
inline std::string IntegerProblem(const std::string& text, bool isUnsigned) {
  if (isUnsigned) {
    uint64_t v = 0;
    return sim::ParseWholeNumber(text, std::numeric_limits<uint64_t>::max(), &v);
  }
  int64_t v = 0;
  return sim::ParseWholeNumber(text, std::numeric_limits<int64_t>::min(), std::numeric_limits<int64_t>::max(), &v);
}

/// A number in [lo, hi], e.g. Within(1, sim::kMaxRobots): "must be in 1..100000, got '0'";
/// reals, Within(0.0, 1.0): "must be in [0, 1], got '2'". Never NaN or infinite.
template <typename T>
CLI::Validator Within(T lo, T hi) {
  constexpr bool whole = std::is_integral<T>::value;
  const std::string range = whole ? FormatBound(lo) + ".." + FormatBound(hi)
                                  : "[" + FormatBound(lo) + ", " + FormatBound(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& input) {
        double v = 0;
        if (!ParseFinite(input, &v) || v < static_cast<double>(lo) || v > static_cast<double>(hi)) {
          return "must be in " + range + ", got '" + input + "'";
        }
        return std::string();
      },
      whole ? range : "in " + range);
}

/// A finite number > 0: "must be a finite number > 0, got 'nan'".
inline CLI::Validator Positive() {
  return CLI::Validator(
      [](std::string& input) {
        double v = 0;
        if (!ParseFinite(input, &v) || !(v > 0)) return "must be a finite number > 0, got '" + input + "'";
        return std::string();
      },
      "POSITIVE");
}

/// A finite number >= lo.
inline CLI::Validator AtLeast(double lo) {
  return CLI::Validator(
      [lo](std::string& input) {
        double v = 0;
        if (!ParseFinite(input, &v) || v < lo) {
          return "must be a finite number >= " + FormatBound(lo) + ", got '" + input + "'";
        }
        return std::string();
      },
      ">= " + FormatBound(lo));
}

/// A file or directory name: not empty (an empty one would silently mean "none").
inline CLI::Validator NonEmptyPath() {
  return CLI::Validator(
      [](std::string& input) { return input.empty() ? std::string("an empty file name") : std::string(); }, "");
}

/// A file a command reads or writes, and the option that named it ("--data", "S.json").
struct NamedPath {
  std::string option;
  std::string path;
};

/// "" unless an output is one of the inputs (the same regular file: device and inode,
/// through symlinks and hard links), else "--trace S.json is the file of --data S.json;
/// write the output elsewhere". Every command checks this before it writes anything.
inline std::string OutputOverInput(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs) {
  for (const NamedPath& out : outputs) {
    for (const NamedPath& in : inputs) {
      if (sim::SameFile(out.path, in.path)) {
        return out.option + " " + out.path + " is the file of " + in.option + " " + in.path +
               ", an input of the same command; write the output elsewhere";
      }
    }
  }
  return "";
}

/// Adds the strict reading of numbers to every option of `app` and its subcommands,
/// after their own checks: an integer option (CLI11's INT and UINT) takes decimal digits
/// only, within the 64-bit range of its sign (an unsigned one nothing negative; CLI11
/// itself refuses what does not fit a narrower type); a real option (FLOAT) takes finite
/// numbers only. Call once, after every option is added.
inline void StrictNumbers(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    const std::string type = opt->get_type_name();
    if (type == "INT" || type == "UINT") {
      const bool isUnsigned = type == "UINT";
      opt->check(CLI::Validator([isUnsigned](std::string& input) { return IntegerProblem(input, isUnsigned); }, ""));
    } else if (type == "FLOAT") {
      opt->check(CLI::Validator(
          [](std::string& input) {
            double v = 0;
            return ParseFinite(input, &v) ? std::string() : "'" + input + "' is not a finite number";
          },
          ""));
    }
  }
  for (CLI::App* sub : app.get_subcommands({})) StrictNumbers(*sub);
}

}  // namespace mrta::app

// Typed field access on parsed JSON with InputError messages "WHERE: FIELD: PROBLEM".
// Private to mrta_io.
#pragma once

#include <cmath>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

#include "mrta/io/scenario_io.h"

namespace mrta::io {

inline std::string TypeName(const nlohmann::json& v) {
  if (v.is_number_integer() || v.is_number_unsigned()) return "an integer";
  if (v.is_number_float()) return "a number";
  if (v.is_string()) return "a string";
  if (v.is_boolean()) return "a boolean";
  if (v.is_null()) return "null";
  if (v.is_array()) return "an array";
  return "an object";
}

/// Calls fn(lineNumber, line) for every non-blank line of a JSON Lines text (1-based).
template <typename Fn>
void ForEachJsonLine(const std::string& text, Fn fn) {
  size_t start = 0;
  int line = 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    ++line;
    const std::string row = text.substr(start, end - start);
    if (row.find_first_not_of(" \t\r") != std::string::npos) fn(line, row);
    start = end + 1;
  }
}

struct FieldReader {
  std::string where;

  [[noreturn]] void Fail(const std::string& field, const std::string& problem) const {
    throw InputError(where + ": " + (field.empty() ? "" : field + ": ") + problem);
  }

  nlohmann::json Parse(const std::string& text) const {
    try {
      return nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
      // e.what() reads "[json.exception.parse_error.101] parse error at line 1, column 5: ..."
      std::string msg = e.what();
      const size_t cut = msg.find("] ");
      Fail("", "invalid JSON: " + (cut == std::string::npos ? msg : msg.substr(cut + 2)));
    }
  }

  const nlohmann::json& Require(const nlohmann::json& obj, const char* key,
                                const std::string& field) const {
    auto it = obj.find(key);
    if (it == obj.end()) Fail(field, "missing");
    return *it;
  }

  double Number(const nlohmann::json& v, const std::string& field) const {
    if (!v.is_number()) Fail(field, "must be a number, got " + TypeName(v));
    const double d = v.get<double>();
    if (!std::isfinite(d)) Fail(field, "must be a finite number");
    return d;
  }

  int Int(const nlohmann::json& v, const std::string& field) const {
    if (v.is_number_float()) {
      const double d = v.get<double>();
      if (d != std::floor(d)) Fail(field, "must be an integer, got " + v.dump());
    } else if (!v.is_number()) {
      Fail(field, "must be an integer, got " + TypeName(v));
    }
    if (v.is_number_unsigned() ? v.get<uint64_t>() > static_cast<uint64_t>(std::numeric_limits<int>::max())
                               : (v.get<double>() > std::numeric_limits<int>::max() ||
                                  v.get<double>() < std::numeric_limits<int>::min())) {
      Fail(field, "integer out of range: " + v.dump());
    }
    return v.is_number_float() ? static_cast<int>(v.get<double>()) : v.get<int>();
  }

  std::string String(const nlohmann::json& v, const std::string& field) const {
    if (!v.is_string()) Fail(field, "must be a string, got " + TypeName(v));
    return v.get<std::string>();
  }
};

}  // namespace mrta::io

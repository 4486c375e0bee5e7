// Writing JSON numbers as Python's repr does (shortest round-trip digits; fixed notation
// for exponents in [-4, 16), else d.ddde±XX; integral values keep ".0"), so that files
// we write match those written by Python's json module byte for byte. Private to mrta_io.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace mrta::io {

/// The shortest digits that read back as `v`, in scientific form ("1.5e-03").
inline std::string ShortestScientific(double v) {
  char buf[64];
#if defined(__EMSCRIPTEN__)
  // Emscripten's libc++ has no floating-point to_chars: the fewest correctly rounded
  // digits that read back exactly (the same digits but in rare ties at a power of two).
  for (int precision = 0; precision < 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*e", precision, v);
    if (std::strtod(buf, nullptr) == v) return buf;
  }
  std::snprintf(buf, sizeof buf, "%.16e", v);
  return buf;
#else
  const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific);
  return std::string(buf, res.ptr);
#endif
}

inline void AppendNumber(std::string& out, double v) {
  if (!std::isfinite(v)) {  // not JSON; never produced for validated data
    out += "null";
    return;
  }
  // Shortest round-trip digits in scientific form: [-]d[.ddd]e[+-]XX
  const std::string sci = ShortestScientific(v);
  const size_t e = sci.find('e');
  const int exp = std::atoi(sci.c_str() + e + 1);
  std::string mant = sci.substr(0, e);
  const bool neg = mant[0] == '-';
  if (neg) mant.erase(0, 1);
  std::string digits;
  for (char c : mant) {
    if (c != '.') digits += c;
  }
  if (neg) out += '-';
  if (exp < -4 || exp >= 16) {
    out += digits[0];
    if (digits.size() > 1) out += "." + digits.substr(1);
    out += 'e';
    out += exp < 0 ? '-' : '+';
    const int a = std::abs(exp);
    if (a < 10) out += '0';
    out += std::to_string(a);
    return;
  }
  if (exp < 0) {
    out += "0." + std::string(-exp - 1, '0') + digits;
  } else if (static_cast<int>(digits.size()) <= exp + 1) {
    out += digits + std::string(exp + 1 - digits.size(), '0') + ".0";
  } else {
    out += digits.substr(0, exp + 1) + "." + digits.substr(exp + 1);
  }
}

}  // namespace mrta::io

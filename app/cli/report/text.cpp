// Text helpers of `mrta report` (text.h).
#include "cli/report/text.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>

#include "mrta/sim/files.h"

namespace mrta::cli::report {

std::string Fmt(const char* format, ...) {
  va_list args, again;
  va_start(args, format);
  va_copy(again, args);
  const int n = std::vsnprintf(nullptr, 0, format, args);
  va_end(args);
  std::string out(n > 0 ? n : 0, '\0');
  if (n > 0) std::vsnprintf(out.data(), out.size() + 1, format, again);
  va_end(again);
  return out;
}

std::string Number(double v) { return std::isnan(v) ? "NaN" : Fmt("%.6g", v); }

std::string MdTable(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                    const std::string& align) {
  std::string out = "|", rule = "|";
  for (size_t c = 0; c < header.size(); ++c) {
    out += " " + header[c] + " |";
    rule += c < align.size() && align[c] == 'l' ? " --- |" : " ---: |";
  }
  out += "\n" + rule + "\n";
  for (const auto& row : rows) {
    out += "|";
    for (const std::string& cell : row) out += " " + cell + " |";
    out += "\n";
  }
  return out;
}

std::string CommandLine(const std::string& command) {
  std::FILE* pipe = popen((command + " 2>/dev/null").c_str(), "r");
  if (!pipe) return "";
  char line[256] = {0};
  const bool got = std::fgets(line, sizeof line, pipe) != nullptr;
  const int status = pclose(pipe);
  std::string s = got && status == 0 ? line : "";
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

std::string FindOnPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "";
  for (size_t at = 0; at <= dirs.size();) {
    const size_t end = std::min(dirs.find(':', at), dirs.size());
    const std::string dir = end > at ? dirs.substr(at, end - at) : ".";
    const std::string candidate = dir + "/" + program;
    if (::access(candidate.c_str(), X_OK) == 0 && !std::filesystem::is_directory(candidate)) return candidate;
    at = end + 1;
  }
  return "";
}

std::string InvokedCommand(const std::string& fallback) {
  std::string raw;
  try {
    raw = sim::ReadWholeFile("/proc/self/cmdline");
  } catch (const std::exception&) {
    return fallback;
  }
  std::string out;
  for (size_t at = 0; at < raw.size();) {
    const size_t end = std::min(raw.find('\0', at), raw.size());
    std::string arg = raw.substr(at, end - at);
    at = end + 1;
    if (arg.empty() || arg.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_./:=,+-@%") !=
                           std::string::npos) {
      std::string quoted = "'";
      for (char c : arg) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
      arg = quoted + "'";
    }
    out += (out.empty() ? "" : " ") + arg;
  }
  return out.empty() ? fallback : out;
}

}  // namespace mrta::cli::report

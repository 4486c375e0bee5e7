#include "settings.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "mrta/sim/files.h"

namespace mrta::studio {

namespace fs = std::filesystem;

void Settings::AddRecent(const std::string& path) {
  std::string abs = path;
  std::error_code ec;
  const fs::path p = fs::absolute(path, ec);
  if (!ec) abs = p.lexically_normal().string();
  recent.erase(std::remove(recent.begin(), recent.end(), abs), recent.end());
  recent.insert(recent.begin(), abs);
  if (recent.size() > 10) recent.resize(10);
}

std::string SettingsDir(const std::string& override) {
  std::string dir = override;
  if (dir.empty()) {
    if (const char* x = std::getenv("XDG_CONFIG_HOME"); x && *x) dir = std::string(x) + "/mrta-studio";
    else if (const char* h = std::getenv("HOME"); h && *h) dir = std::string(h) + "/.config/mrta-studio";
    else dir = ".mrta-studio";
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  return dir;
}

Settings LoadSettings(const std::string& dir) {
  Settings s;
  std::string text;
  try {
    text = sim::ReadWholeFile(dir + "/settings.ini", {sim::kMaxTextFileBytes, sim::Pipes::kRefuse, "settings file"});
  } catch (const std::exception&) {
    return s;
  }
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const size_t eq = line.find('=');
    if (eq == std::string::npos || line[0] == '#') continue;
    const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    if (key == "theme" && (value == "dark" || value == "light" || value == "classic")) s.theme = value;
    else if (key == "recent" && !value.empty() && s.recent.size() < 10) s.recent.push_back(value);
    else if (key == "policy") s.policy = value;
    else if (key == "policy_picked") s.policyPicked = value == "1";
    else if (key == "speed") {
      const double v = std::atof(value.c_str());
      if (v >= 0.1 && v <= 100) s.speed = v;
    } else if (key == "font_size") {
      const double v = std::atof(value.c_str());
      if (v >= 10 && v <= 32) s.fontSize = static_cast<float>(v);
    }
  }
  return s;
}

std::string SaveSettings(const std::string& dir, const Settings& s) {
  std::ostringstream out;
  out << "# MRTA Studio settings (written by the studio)\n";
  out << "theme=" << s.theme << "\n";
  out << "policy=" << s.policy << "\n";
  if (s.policyPicked) out << "policy_picked=1\n";
  out << "speed=" << s.speed << "\n";
  out << "font_size=" << s.fontSize << "\n";
  for (const std::string& r : s.recent) out << "recent=" << r << "\n";
  try {
    sim::WriteFileAtomic(dir + "/settings.ini", out.str());
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace mrta::studio

// What the studio remembers between runs: theme, recent files, the last policy and
// playback speed (key=value lines, written atomically), and ImGui's window layout (an
// imgui.ini beside it).
#pragma once

#include <string>
#include <vector>

namespace mrta::studio {

struct Settings {
  std::string theme = "dark";          ///< dark, light, classic
  std::vector<std::string> recent;     ///< newest first, at most 10
  std::string policy;                  ///< last policy spec ("" = the shipped default)
  /// `policy` was asked for or picked (policy_picked=1), so it does not follow the kind
  /// of scenario; files from before this key leave it false, a remembered default then
  /// following as it did.
  bool policyPicked = false;
  double speed = 1.0;                  ///< playback speed
  float fontSize = 15.0f;

  void AddRecent(const std::string& path);
};

/// The settings directory: `override` if set, else $XDG_CONFIG_HOME/mrta-studio or
/// ~/.config/mrta-studio (created).
std::string SettingsDir(const std::string& override);
/// Reads DIR/settings.ini; unknown keys and bad values are ignored (defaults kept).
Settings LoadSettings(const std::string& dir);
/// Writes DIR/settings.ini atomically; returns "" or the problem.
std::string SaveSettings(const std::string& dir, const Settings& settings);

}  // namespace mrta::studio

#include "file_dialog.h"

#include <algorithm>
#include <cstring>
#include <filesystem>

#include <imgui.h>

namespace mrta::studio {

namespace fs = std::filesystem;

void FileDialog::Open(Mode mode, const std::string& title, const std::string& startPath,
                      std::vector<std::string> extensions) {
  m_mode = mode;
  m_title = title;
  m_extensions = std::move(extensions);
  std::error_code ec;
  fs::path start = startPath.empty() ? fs::current_path(ec) : fs::path(startPath);
  std::string name;
  if (!fs::is_directory(start, ec)) {
    name = start.filename().string();
    start = start.parent_path();
  }
  if (start.empty()) start = fs::current_path(ec);
  std::snprintf(m_dir, sizeof m_dir, "%s", fs::absolute(start, ec).lexically_normal().string().c_str());
  std::snprintf(m_name, sizeof m_name, "%s", name.c_str());
  m_open = m_justOpened = true;
  m_error.clear();
  List();
}

void FileDialog::List() {
  m_entries.clear();
  m_selected = -1;
  std::error_code ec;
  for (fs::directory_iterator it(m_dir, fs::directory_options::skip_permission_denied, ec), end; !ec && it != end;
       it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    Entry e;
    e.name = name;
    e.directory = it->is_directory(ec);
    if (!e.directory) {
      const std::string ext = it->path().extension().string();
      if (!m_extensions.empty() &&
          std::find(m_extensions.begin(), m_extensions.end(), ext) == m_extensions.end()) {
        continue;
      }
      e.size = it->file_size(ec);
    }
    m_entries.push_back(e);
  }
  if (ec) m_error = std::string(m_dir) + ": " + ec.message();
  std::sort(m_entries.begin(), m_entries.end(), [](const Entry& a, const Entry& b) {
    return a.directory != b.directory ? a.directory : a.name < b.name;
  });
}

bool FileDialog::Draw() {
  if (!m_open) return false;
  if (m_justOpened) {
    ImGui::OpenPopup(m_title.c_str());
    m_justOpened = false;
  }
  bool accepted = false;
  ImGui::SetNextWindowSize(ImVec2(640, 460), ImGuiCond_Appearing);
  bool keep = true;
  if (ImGui::BeginPopupModal(m_title.c_str(), &keep)) {
    ImGui::SetNextItemWidth(-70);
    if (ImGui::InputText("##dir", m_dir, sizeof m_dir, ImGuiInputTextFlags_EnterReturnsTrue)) List();
    ImGui::SameLine();
    if (ImGui::Button("Up")) {
      const fs::path parent = fs::path(m_dir).parent_path();
      std::snprintf(m_dir, sizeof m_dir, "%s", parent.string().c_str());
      List();
    }
    if (!m_error.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", m_error.c_str());
    const float footer = ImGui::GetFrameHeightWithSpacing() * 2.2f;
    std::string enter;
    if (ImGui::BeginChild("entries", ImVec2(0, -footer), true)) {
      for (int i = 0; i < static_cast<int>(m_entries.size()); ++i) {
        const Entry& e = m_entries[i];
        char label[512];
        if (e.directory) std::snprintf(label, sizeof label, "[dir]  %s", e.name.c_str());
        else std::snprintf(label, sizeof label, "       %s", e.name.c_str());
        if (ImGui::Selectable(label, m_selected == i, ImGuiSelectableFlags_AllowDoubleClick)) {
          m_selected = i;
          if (!e.directory) std::snprintf(m_name, sizeof m_name, "%s", e.name.c_str());
          if (ImGui::IsMouseDoubleClicked(0)) enter = e.name;
        }
        if (!e.directory) {
          ImGui::SameLine(ImGui::GetWindowWidth() - 110);
          ImGui::TextDisabled("%8.1f kB", e.size / 1024.0);
        }
      }
    }
    ImGui::EndChild();
    ImGui::SetNextItemWidth(-170);
    const bool typed = ImGui::InputText("##name", m_name, sizeof m_name, ImGuiInputTextFlags_EnterReturnsTrue);
    ImGui::SameLine();
    const bool ok = ImGui::Button(m_mode == Mode::kOpen ? "Open" : "Save", ImVec2(75, 0));
    ImGui::SameLine();
    if (ImGui::Button("Cancel", ImVec2(75, 0))) keep = false;
    if (!enter.empty()) {
      const fs::path p = fs::path(m_dir) / enter;
      std::error_code ec;
      if (fs::is_directory(p, ec)) {
        std::snprintf(m_dir, sizeof m_dir, "%s", p.lexically_normal().string().c_str());
        List();
      } else {
        m_result = p.string();
        accepted = true;
      }
    } else if ((ok || typed) && m_name[0]) {
      const fs::path p = fs::path(m_name).is_absolute() ? fs::path(m_name) : fs::path(m_dir) / m_name;
      std::error_code ec;
      if (fs::is_directory(p, ec)) {
        std::snprintf(m_dir, sizeof m_dir, "%s", p.lexically_normal().string().c_str());
        m_name[0] = 0;
        List();
      } else {
        m_result = p.lexically_normal().string();
        accepted = true;
      }
    }
    if (accepted || !keep) {
      ImGui::CloseCurrentPopup();
      m_open = false;
    }
    ImGui::EndPopup();
  } else {
    m_open = false;
  }
  return accepted;
}

void OfferSavedFile(const std::string& /*path*/) {}

void OfferShareLink(const std::string& link) { ImGui::SetClipboardText(link.c_str()); }

}  // namespace mrta::studio

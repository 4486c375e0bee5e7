#include "file_dialog.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>

#include <imgui.h>

namespace mrta::studio {

namespace fs = std::filesystem;

struct FileDialog::Browser {
  char dir[1024] = {0};
  char name[256] = {0};
  struct Entry {
    std::string name;
    bool directory = false;
    uintmax_t size = 0;
  };
  std::vector<Entry> entries;
  int selected = -1;
};

FileDialog::FileDialog() : m_browser(std::make_unique<Browser>()) {}
FileDialog::~FileDialog() = default;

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
  std::snprintf(m_browser->dir, sizeof m_browser->dir, "%s", fs::absolute(start, ec).lexically_normal().string().c_str());
  std::snprintf(m_browser->name, sizeof m_browser->name, "%s", name.c_str());
  m_open = m_justOpened = true;
  m_error.clear();
  List();
}

void FileDialog::List() {
  m_browser->entries.clear();
  m_browser->selected = -1;
  std::error_code ec;
  for (fs::directory_iterator it(m_browser->dir, fs::directory_options::skip_permission_denied, ec), end; !ec && it != end;
       it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    Browser::Entry e;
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
    m_browser->entries.push_back(e);
  }
  if (ec) m_error = std::string(m_browser->dir) + ": " + ec.message();
  std::sort(m_browser->entries.begin(), m_browser->entries.end(), [](const Browser::Entry& a, const Browser::Entry& b) {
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
    if (ImGui::InputText("##dir", m_browser->dir, sizeof m_browser->dir, ImGuiInputTextFlags_EnterReturnsTrue)) List();
    ImGui::SameLine();
    if (ImGui::Button("Up")) {
      const fs::path parent = fs::path(m_browser->dir).parent_path();
      std::snprintf(m_browser->dir, sizeof m_browser->dir, "%s", parent.string().c_str());
      List();
    }
    if (!m_error.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", m_error.c_str());
    const float footer = ImGui::GetFrameHeightWithSpacing() * 2.2f;
    std::string enter;
    if (ImGui::BeginChild("entries", ImVec2(0, -footer), true)) {
      for (int i = 0; i < static_cast<int>(m_browser->entries.size()); ++i) {
        const Browser::Entry& e = m_browser->entries[i];
        char label[512];
        if (e.directory) std::snprintf(label, sizeof label, "[dir]  %s", e.name.c_str());
        else std::snprintf(label, sizeof label, "       %s", e.name.c_str());
        if (ImGui::Selectable(label, m_browser->selected == i, ImGuiSelectableFlags_AllowDoubleClick)) {
          m_browser->selected = i;
          if (!e.directory) std::snprintf(m_browser->name, sizeof m_browser->name, "%s", e.name.c_str());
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
    const bool typed = ImGui::InputText("##name", m_browser->name, sizeof m_browser->name, ImGuiInputTextFlags_EnterReturnsTrue);
    ImGui::SameLine();
    const bool ok = ImGui::Button(m_mode == Mode::kOpen ? "Open" : "Save", ImVec2(75, 0));
    ImGui::SameLine();
    if (ImGui::Button("Cancel", ImVec2(75, 0))) keep = false;
    if (!enter.empty()) {
      const fs::path p = fs::path(m_browser->dir) / enter;
      std::error_code ec;
      if (fs::is_directory(p, ec)) {
        std::snprintf(m_browser->dir, sizeof m_browser->dir, "%s", p.lexically_normal().string().c_str());
        List();
      } else {
        m_result = p.string();
        accepted = true;
      }
    } else if ((ok || typed) && m_browser->name[0]) {
      const fs::path p = fs::path(m_browser->name).is_absolute() ? fs::path(m_browser->name) : fs::path(m_browser->dir) / m_browser->name;
      std::error_code ec;
      if (fs::is_directory(p, ec)) {
        std::snprintf(m_browser->dir, sizeof m_browser->dir, "%s", p.lexically_normal().string().c_str());
        m_browser->name[0] = 0;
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

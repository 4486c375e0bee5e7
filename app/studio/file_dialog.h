// A file browser in ImGui (no native dialogs on every platform): a path field,
// directory listing with folders first, filtering by extension, and for saving a
// file-name field. Opened with Open(); Draw() returns true once when the user accepts.
//
// One implementation per platform, chosen in CMake: file_dialog.cpp (the desktop: the
// browser above, over the real file system) and file_dialog_web.cpp (the page: the
// browser's own file picker, whose file the page writes into Emscripten's in-memory file
// system; saving writes there too and the page downloads the file).
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace mrta::studio {

class FileDialog {
 public:
  enum class Mode { kOpen, kSave };

  FileDialog();
  ~FileDialog();
  FileDialog(const FileDialog&) = delete;
  FileDialog& operator=(const FileDialog&) = delete;

  /// `extensions` like {".json", ".jsonl"}; empty = every file.
  void Open(Mode mode, const std::string& title, const std::string& startPath,
            std::vector<std::string> extensions);
  /// Draws the modal when open; returns true the frame the user accepts (see path()).
  bool Draw();
  bool IsOpen() const { return m_open; }
  const std::string& path() const { return m_result; }

 private:
  /// The desktop's browser: the folder shown, the name typed, the listing and the row
  /// selected. Defined by the platform's file (file_dialog.cpp); the page's picker needs
  /// none of it (file_dialog_web.cpp defines it empty).
  struct Browser;
  void List();

  Mode m_mode = Mode::kOpen;
  std::string m_title;
  std::vector<std::string> m_extensions;
  bool m_open = false, m_justOpened = false;
  std::string m_result, m_error;
  std::unique_ptr<Browser> m_browser;  // owned; never null
};

/// Hands a file the studio has just written (a saved scenario) to the user: nothing to
/// do on the desktop, where it is already where they chose; the web page downloads it.
void OfferSavedFile(const std::string& path);

/// Puts a share link where the user can paste it: the clipboard on the desktop; in the
/// page, the browser's clipboard, or a text box to copy it from where that is refused.
void OfferShareLink(const std::string& link);

}  // namespace mrta::studio

// The web page's file dialog (file_dialog.h): opening shows the browser's file picker;
// the page (web/site/mrta-page.js) writes the chosen file into Emscripten's in-memory
// file system under /uploads/ and calls mrta_file_picked(path), and Draw() hands that
// path over once. Saving needs no dialog: the file is written under /downloads/ (or
// where it was opened from) and OfferSavedFile() has the page download it.
#include <emscripten.h>

#include <filesystem>
#include <string>

#include "file_dialog.h"

namespace mrta::studio {

namespace {

/// A file the page's picker delivered and no dialog has taken yet.
std::string& PickedFile() {
  static std::string picked;
  return picked;
}

EM_JS(void, PageShowPicker, (const char* accept), {
  if (Module.mrtaPage) Module.mrtaPage.showPicker(UTF8ToString(accept));
});

EM_JS(void, PageDownload, (const char* path), {
  if (Module.mrtaPage) Module.mrtaPage.download(UTF8ToString(path));
});

EM_JS(void, PageCopyLink, (const char* link), {
  if (Module.mrtaPage) Module.mrtaPage.copyLink(UTF8ToString(link));
});

}  // namespace

struct FileDialog::Browser {};  // the browser's own picker shows the files

FileDialog::FileDialog() : m_browser(std::make_unique<Browser>()) {}
FileDialog::~FileDialog() = default;

void FileDialog::Open(Mode mode, const std::string& title, const std::string& startPath,
                      std::vector<std::string> extensions) {
  m_mode = mode;
  m_title = title;
  m_extensions = std::move(extensions);
  m_error.clear();
  PickedFile().clear();
  if (mode == Mode::kSave) {
    // Where the file is written before the page downloads it (the browser picks the
    // folder): beside where it came from, else /downloads/.
    const std::filesystem::path start(startPath);
    std::error_code ec;
    std::filesystem::create_directories("/downloads", ec);
    m_result = start.is_absolute() ? start.string() : "/downloads/" + start.filename().string();
    m_justOpened = true;  // accepted at the next Draw()
    m_open = false;
    return;
  }
  std::string accept;
  for (const std::string& e : m_extensions) accept += (accept.empty() ? "" : ",") + e;
  PageShowPicker(accept.c_str());
  // The browser's picker is its own modal window: the studio goes on drawing, and the
  // map keeps its input (a cancelled picker sends nothing back).
  m_open = false;
  m_justOpened = true;
}

bool FileDialog::Draw() {
  if (!m_justOpened) return false;
  if (m_mode == Mode::kSave) {
    m_justOpened = false;
    return true;
  }
  if (PickedFile().empty()) return false;
  m_result = PickedFile();
  PickedFile().clear();
  m_justOpened = false;
  return true;
}

void FileDialog::List() {}

void OfferSavedFile(const std::string& path) { PageDownload(path.c_str()); }

void OfferShareLink(const std::string& link) { PageCopyLink(link.c_str()); }

}  // namespace mrta::studio

/// The page's picker wrote the chosen file at `path` (in the in-memory file system).
extern "C" EMSCRIPTEN_KEEPALIVE void mrta_file_picked(const char* path) { mrta::studio::PickedFile() = path; }

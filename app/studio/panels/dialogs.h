// The studio's modal and transient windows: the file dialog (opened for whatever the
// model's file request is for), the problem popup, and the keyboard-and-mouse help.
#pragma once

#include <optional>
#include <string>

#include "file_dialog.h"
#include "studio_model.h"

namespace mrta::studio {

/// A file the user accepted in the dialog, and what it was asked for.
struct ChosenFile {
  FilePurpose purpose = FilePurpose::kOpen;
  std::string path;
};

class DialogsPanel {
 public:
  /// Opens the dialog the model asks for, draws it, and returns the file accepted this
  /// frame. Publishes whether a dialog is open in the model.
  std::optional<ChosenFile> DrawFileDialog(StudioModel& model);
  /// Draws the problem popup (while the model has an error) and the help window.
  void DrawPopups(StudioModel& model);

 private:
  FileDialog m_fileDialog;
  FilePurpose m_purpose = FilePurpose::kOpen;  // of the open dialog
};

}  // namespace mrta::studio

// libmrta_train_plugin.so: the LibTorch half behind one C entry point, which
// LoadTrainingLibrary (library.h) looks up after dlopen.
#include "mrta/train/library.h"

extern "C" __attribute__((visibility("default"))) const mrta::train::TrainingLibrary* MrtaTrainingLibrary() {
  return &mrta::train::LinkedTrainingLibrary();
}

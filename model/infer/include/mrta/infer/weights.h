// The one weight-file format of the project: written from LibTorch (mrta_train), read
// by both halves. Version 1, little-endian:
//   "MRTAWTS\0" | u32 version | u32 n, config text (ModelConfig::ToText) |
//   u32 tensors | per tensor: u32 n, name | u32 ndim | i64 dims[ndim] | f32 data |
//   u32 CRC-32 (IEEE) of every byte before it.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "mrta/infer/config.h"

namespace mrta::infer {

/// A bad weight file. what() names the file and the problem on one line, e.g.
/// "cam.bin: truncated (tensor 3 'enc.f.weight' needs 65536 bytes, 120 left)".
class WeightError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

constexpr uint32_t kWeightFormatVersion = 1;

/// A float32 tensor, row-major.
struct Tensor {
  std::vector<int64_t> shape;
  std::vector<float> data;
  int64_t Size() const;
};

/// What a network was trained on beyond its architecture: the task counts and fleet
/// sizes of its training instances (the trainer's tasks_min..tasks_max and
/// robots_min..robots_max). Optional keys of the config text, after the architecture's:
/// "trained_tasks=MIN..MAX", "trained_robots=MIN..MAX". Files written before them and
/// untrained files (mrta init) have none (Recorded() false; see training_range.h for
/// what is assumed then). Not part of the architecture: Interpolate and init= ignore it.
struct TrainedRanges {
  int tasksMin = 0, tasksMax = 0;
  int robotsMin = 0, robotsMax = 0;
  bool Recorded() const { return tasksMax > 0 && robotsMax > 0; }
  /// The two lines, or "" when not recorded.
  std::string ToText() const;
};

/// Config plus named tensors; a plain value.
struct WeightFile {
  ModelConfig config;
  TrainedRanges trained;
  std::map<std::string, Tensor> tensors;

  /// Serialised bytes (see the file comment).
  std::string Serialize() const;
  /// Parses bytes; `source` names them in errors. Checks magic, version, bounds, CRC,
  /// config and architecture (Validate). Throws WeightError.
  static WeightFile Parse(const std::string& bytes, const std::string& source);
  static WeightFile Read(const std::string& path);
  /// The config alone, from the file's first bytes (a regular file's): its magic,
  /// version and config text are checked, nothing else (Read the file to use it).
  /// Throws WeightError. For telling a CAM's file from an AM's without reading it all.
  static ModelConfig ReadConfig(const std::string& path);
  /// Writes atomically. Throws std::runtime_error on I/O failure.
  void Write(const std::string& path) const;

  /// "" if the tensors are exactly ArchitectureTensors(config) (names, shapes) with
  /// finite values, else the first problem.
  std::string Validate() const;
  /// The tensor `name`; throws WeightError if absent.
  const Tensor& Get(const std::string& name) const;
  /// Parameters per block ("encoder", "decoder", "context"), in block order, and total.
  std::vector<std::pair<std::string, int64_t>> ParameterCounts() const;
};

/// WeightFile::Read spread over calls, for callers that must not run long at a time (the
/// web page's frames): each Step() does one bounded piece: reading the file, its header,
/// about kStepBytes of its checksum or of its tensors, or their check (Validate). The file
/// read and every message are Read's. Used by one thread at a time.
class WeightFileReader {
 public:
  /// Bytes of the file a piece checksums or parses (in the web page about 2 ms of the
  /// checksum, at a load of 5 on 2 cores; the file's read, one piece, about 3 ms a MB).
  static constexpr uint64_t kStepBytes = 256 << 10;

  /// Reads nothing yet: the first Step() reads the file.
  explicit WeightFileReader(std::string path);
  ~WeightFileReader();
  WeightFileReader(const WeightFileReader&) = delete;
  WeightFileReader& operator=(const WeightFileReader&) = delete;

  /// The next piece; true once the file is read (then Take it). Throws WeightError as
  /// Read does, at the piece that finds the problem.
  bool Step();
  /// The file, once Step() returned true (std::logic_error before).
  WeightFile Take();

  struct Impl;  // weights.cpp's, also Parse's and Read's

 private:
  std::unique_ptr<Impl> m_impl;
};

/// `w` with the decoder's dynamic features widened to `dynamic` (none -> slack -> rivals ->
/// last -> cover): the dec.dyn_* maps gain zero columns, so the policy decides exactly as before.
/// Throws WeightError if `dynamic` has fewer features than `w` already has.
WeightFile WidenDynamic(const WeightFile& w, DynamicKind dynamic);
/// The same, also gaining the fleet code `fleet` (none -> hat, pooled context only): the
/// map dec.fleet starts at zero, so the query, and every decision, is as before. A code is
/// never lost or changed (WeightError).
WeightFile WidenDynamic(const WeightFile& w, DynamicKind dynamic, FleetCode fleet);

/// Weight-space interpolation (1 - t) a + t b, tensor by tensor: between a policy and a
/// fine-tuned descendant of it, a point that keeps the first's behaviour where the
/// fine-tuning drifted and some of the second's gains (Wortsman et al., "Robust
/// fine-tuning of zero-shot models", 2022). The two must share the architecture except for
/// the dynamic features and the fleet code (the one with fewer dynamic features, or without a
/// fleet code, is widened first, WidenDynamic) and `actions`
/// (which has no tensors; the result takes B's). t in [0, 1].
/// Throws WeightError naming the first difference.
WeightFile Interpolate(const WeightFile& a, const WeightFile& b, double t);

/// CRC-32 (IEEE 802.3, as zlib's crc32).
uint32_t Crc32(const void* data, size_t size);

}  // namespace mrta::infer

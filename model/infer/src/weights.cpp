#include "mrta/infer/weights.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "mrta/sim/files.h"

namespace mrta::infer {

namespace {

constexpr char kMagic[8] = {'M', 'R', 'T', 'A', 'W', 'T', 'S', '\0'};
constexpr uint32_t kMaxNameBytes = 4096;
constexpr uint32_t kMaxConfigBytes = 1 << 16;
constexpr uint32_t kMaxDims = 8;
/// A weight file is at most sim::kMaxWeightFileBytes, so no tensor has more float32s.
constexpr uint64_t kMaxTensorElements = sim::kMaxWeightFileBytes / 4;

void PutU32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((v >> (8 * i)) & 0xFF);
}
void PutI64(std::string& out, int64_t v) {
  const uint64_t u = static_cast<uint64_t>(v);
  for (int i = 0; i < 8; ++i) out += static_cast<char>((u >> (8 * i)) & 0xFF);
}

/// Bounds-checked little-endian reader over untrusted bytes.
class Reader {
 public:
  Reader(const std::string& bytes, size_t end, std::string source)
      : m_bytes(bytes), m_end(end), m_source(std::move(source)) {}
  [[noreturn]] void Fail(const std::string& what) const { throw WeightError(m_source + ": " + what); }
  uint64_t Left() const { return m_end - m_pos; }
  void Need(uint64_t n, const std::string& what) const {  // 64-bit: no wrap in 32-bit WebAssembly
    if (n > Left()) {
      Fail("truncated (" + what + " needs " + std::to_string(n) + " bytes, " + std::to_string(Left()) + " left)");
    }
  }
  uint32_t U32(const std::string& what) {
    Need(4, what);
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(static_cast<uint8_t>(m_bytes[m_pos + i])) << (8 * i);
    m_pos += 4;
    return v;
  }
  int64_t I64(const std::string& what) {
    Need(8, what);
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(static_cast<uint8_t>(m_bytes[m_pos + i])) << (8 * i);
    m_pos += 8;
    return static_cast<int64_t>(v);
  }
  std::string Bytes(size_t n, const std::string& what) {
    Need(n, what);
    std::string s = m_bytes.substr(m_pos, n);
    m_pos += n;
    return s;
  }
  /// Moves past `n` bytes without copying them.
  void Skip(uint64_t n, const std::string& what) {
    Need(n, what);
    m_pos += static_cast<size_t>(n);
  }
  void Floats(float* out, size_t count, const std::string& what) {
    Need(count * 4, what);
    for (size_t i = 0; i < count; ++i) {
      uint32_t v = 0;
      for (int b = 0; b < 4; ++b) v |= static_cast<uint32_t>(static_cast<uint8_t>(m_bytes[m_pos + 4 * i + b])) << (8 * b);
      std::memcpy(out + i, &v, 4);
    }
    m_pos += count * 4;
  }

 private:
  const std::string& m_bytes;
  size_t m_end;
  size_t m_pos = 0;
  std::string m_source;
};

/// Takes the optional trained_* lines out of a config text into `trained`; "" or the problem.
std::string TakeTrainedRanges(std::string* text, TrainedRanges* trained) {
  std::istringstream in(*text);
  std::string rest;
  for (std::string line; std::getline(in, line);) {
    const size_t eq = line.find('=');
    const std::string key = line.substr(0, eq);
    if (key != "trained_tasks" && key != "trained_robots") {
      rest += line + "\n";
      continue;
    }
    // MIN..MAX, whole numbers, 1 <= MIN <= MAX <= 1e6.
    const std::string value = eq == std::string::npos ? "" : line.substr(eq + 1);
    const size_t dots = value.find("..");
    char* end = nullptr;
    const long lo = dots == std::string::npos ? -1 : std::strtol(value.c_str(), &end, 10);
    const bool loOk = dots != std::string::npos && end == value.c_str() + dots;
    const long hi = loOk ? std::strtol(value.c_str() + dots + 2, &end, 10) : -1;
    if (!loOk || *end != '\0' || dots + 2 == value.size() || lo < 1 || hi < lo || hi > 1000000) {
      return "config " + line + " is not " + key + "=MIN..MAX (whole numbers, 1 <= MIN <= MAX)";
    }
    (key == "trained_tasks" ? trained->tasksMin : trained->robotsMin) = static_cast<int>(lo);
    (key == "trained_tasks" ? trained->tasksMax : trained->robotsMax) = static_cast<int>(hi);
  }
  if ((trained->tasksMax > 0) != (trained->robotsMax > 0)) return "config has only one of trained_tasks and trained_robots";
  *text = rest;
  return "";
}

std::string ShapeText(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

/// The config text after the version (its length, then the text) into `w`'s config and
/// trained ranges; throws WeightError.
/// The magic and the format version at the start of `bytes` (a whole file, or its first
/// bytes); leaves `r` (reading `bytes`) after them.
void ReadHeader(const std::string& bytes, Reader* r, const std::string& source) {
  if (bytes.size() < sizeof kMagic || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) {
    throw WeightError(source + ": not an MRTA weight file (bad magic)");
  }
  if (bytes.size() < sizeof kMagic + 8) {
    throw WeightError(source + ": truncated (" + std::to_string(bytes.size()) + " bytes, not even a header)");
  }
  r->Skip(sizeof kMagic, "magic");
  const uint32_t version = r->U32("version");
  if (version != kWeightFormatVersion) {
    throw WeightError(source + ": weight format version " + std::to_string(version) + ", this build reads version " +
                      std::to_string(kWeightFormatVersion));
  }
}

void ParseConfig(Reader* r, WeightFile* w) {
  const uint32_t cfgLen = r->U32("config length");
  if (cfgLen > kMaxConfigBytes) r->Fail("config of " + std::to_string(cfgLen) + " bytes is too large");
  std::string text = r->Bytes(cfgLen, "config");
  std::string problem = TakeTrainedRanges(&text, &w->trained);
  if (problem.empty()) problem = w->config.FromText(text);
  if (!problem.empty()) r->Fail(problem);
}

/// The structure between the version and the checksum, parsed a few tensors at a time;
/// throws WeightError. `bytes` must outlive it.
class BodyParser {
 public:
  BodyParser(const std::string& bytes, size_t body, const std::string& source) : m_r(bytes, body, source) {}
  /// The header and config (the first call), then tensors until at least `budgetBytes`
  /// of the file are parsed (at least one tensor); true once the whole body is.
  bool Step(uint64_t budgetBytes);
  WeightFile& Parsed() { return m_w; }

 private:
  Reader m_r;
  WeightFile m_w;
  bool m_header = false;
  uint32_t m_count = 0;  // tensors in the file
  uint32_t m_next = 0;   // the next one to parse
};

bool BodyParser::Step(uint64_t budgetBytes) {
  Reader& r = m_r;
  WeightFile& w = m_w;
  if (!m_header) {
    r.Bytes(sizeof kMagic + 4, "header");
    ParseConfig(&r, &w);
    m_count = r.U32("tensor count");
    m_header = true;
  }
  const uint64_t left = r.Left();
  while (m_next < m_count && left - r.Left() < budgetBytes) {
    const uint32_t i = m_next++;
    const std::string at = "tensor " + std::to_string(i);
    const uint32_t nameLen = r.U32(at + " name length");
    if (nameLen == 0 || nameLen > kMaxNameBytes) r.Fail(at + ": bad name length " + std::to_string(nameLen));
    const std::string name = r.Bytes(nameLen, at + " name");
    const uint32_t ndim = r.U32(at + " '" + name + "' rank");
    if (ndim > kMaxDims) r.Fail(at + " '" + name + "': rank " + std::to_string(ndim) + " > " + std::to_string(kMaxDims));
    // The whole shape first, then its size: checked against the bytes left (and so the
    // file's size) before anything is allocated, without overflow in the product.
    Tensor t;
    uint64_t elems = 1;
    bool overflow = false;
    for (uint32_t d = 0; d < ndim; ++d) {
      const int64_t dim = r.I64(at + " '" + name + "' shape");
      if (dim < 0 || dim > (int64_t{1} << 31)) r.Fail(at + " '" + name + "': bad dimension " + std::to_string(dim));
      t.shape.push_back(dim);
      if (dim != 0 && elems > kMaxTensorElements / static_cast<uint64_t>(dim)) overflow = true;
      elems = overflow ? elems : elems * static_cast<uint64_t>(dim);
    }
    if (overflow || elems > kMaxTensorElements) {
      r.Fail(at + " '" + name + "' of shape " + ShapeText(t.shape) + " has more than " +
             std::to_string(kMaxTensorElements) + " elements (the format's limit)");
    }
    r.Need(elems * 4, at + " '" + name + "' of shape " + ShapeText(t.shape));
    t.data.resize(elems);
    r.Floats(t.data.data(), elems, at + " '" + name + "'");
    if (!w.tensors.emplace(name, std::move(t)).second) r.Fail("tensor '" + name + "' appears twice");
  }
  if (m_next < m_count) return false;
  if (r.Left() != 0) r.Fail(std::to_string(r.Left()) + " unexpected bytes after the last tensor");
  return true;
}

/// CRC-32 of `size` more bytes, from the running value `crc` (0xFFFFFFFF at the start;
/// the CRC is the last value ^ 0xFFFFFFFF).
uint32_t Crc32Update(uint32_t crc, const void* data, size_t size) {
  static uint32_t table[256];
  static const bool init = [] {
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      table[i] = c;
    }
    return true;
  }();
  (void)init;
  const auto* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < size; ++i) crc = table[(crc ^ p[i]) & 0xFF] ^ (crc >> 8);
  return crc;
}

}  // namespace

uint32_t Crc32(const void* data, size_t size) { return Crc32Update(0xFFFFFFFFu, data, size) ^ 0xFFFFFFFFu; }

std::string TrainedRanges::ToText() const {
  if (!Recorded()) return "";
  return "trained_tasks=" + std::to_string(tasksMin) + ".." + std::to_string(tasksMax) + "\ntrained_robots=" +
         std::to_string(robotsMin) + ".." + std::to_string(robotsMax) + "\n";
}

int64_t Tensor::Size() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

std::string WeightFile::Serialize() const {
  std::string out(kMagic, sizeof kMagic);
  PutU32(out, kWeightFormatVersion);
  const std::string cfg = config.ToText() + trained.ToText();
  PutU32(out, static_cast<uint32_t>(cfg.size()));
  out += cfg;
  PutU32(out, static_cast<uint32_t>(tensors.size()));
  for (const auto& [name, t] : tensors) {
    PutU32(out, static_cast<uint32_t>(name.size()));
    out += name;
    PutU32(out, static_cast<uint32_t>(t.shape.size()));
    for (int64_t d : t.shape) PutI64(out, d);
    for (float f : t.data) {
      uint32_t v;
      std::memcpy(&v, &f, 4);
      PutU32(out, v);
    }
  }
  PutU32(out, Crc32(out.data(), out.size()));
  return out;
}

/// Parse and Read, in pieces (WeightFileReader::Step): the file (Read), its header, its
/// checksum, its body and its architecture, each piece at most about `budget` bytes of it.
struct WeightFileReader::Impl {
  enum class Stage { kRead, kHeader, kChecksum, kBody, kValidate, kDone };
  Stage stage = Stage::kRead;
  std::string source;  // the path (Read) or the name of the bytes (Parse)
  std::string read;    // the file's bytes, when Read here
  const std::string* bytes = &read;  // the bytes parsed: `read`, or Parse's caller's
  uint64_t budget = kStepBytes;
  size_t body = 0;     // bytes before the checksum
  size_t crcAt = 0;    // the running checksum covers bytes [0, crcAt)
  uint32_t crc = 0xFFFFFFFFu;
  bool crcOk = false;
  std::unique_ptr<BodyParser> parser;  // reads `bytes`

  bool Step();
};

bool WeightFileReader::Impl::Step() {
  switch (stage) {
    case Stage::kRead:
      try {
        // A binary format: a regular file, whose size is known.
        read = sim::ReadWholeFile(source, {sim::kMaxWeightFileBytes, sim::Pipes::kRefuse, "weight file"});
      } catch (const std::runtime_error& e) {
        throw WeightError(e.what());
      }
      stage = Stage::kHeader;
      return false;
    case Stage::kHeader: {
      Reader head(*bytes, bytes->size(), source);
      ReadHeader(*bytes, &head, source);
      body = bytes->size() - 4;
      stage = Stage::kChecksum;
      return false;
    }
    case Stage::kChecksum: {
      // The structure comes next, so that a truncated file says where it ends; then the
      // CRC of everything before the last four bytes (a failed structure with a bad CRC
      // is reported as both); then the architecture.
      const size_t n = static_cast<size_t>(std::min<uint64_t>(budget, body - crcAt));
      crc = Crc32Update(crc, bytes->data() + crcAt, n);
      crcAt += n;
      if (crcAt < body) return false;
      Reader tail(*bytes, bytes->size(), source);
      tail.Skip(body, "body");
      crcOk = (crc ^ 0xFFFFFFFFu) == tail.U32("checksum");
      parser = std::make_unique<BodyParser>(*bytes, body, source);
      stage = Stage::kBody;
      return false;
    }
    case Stage::kBody:
      try {
        if (!parser->Step(budget)) return false;
      } catch (const WeightError& e) {
        if (crcOk) throw;
        throw WeightError(source + ": truncated or corrupted (checksum mismatch; " +
                          std::string(e.what()).substr(source.size() + 2) + ")");
      }
      if (!crcOk) throw WeightError(source + ": corrupted (checksum mismatch)");
      stage = Stage::kValidate;
      return false;
    case Stage::kValidate: {
      const std::string arch = parser->Parsed().Validate();
      if (!arch.empty()) throw WeightError(source + ": " + arch);
      stage = Stage::kDone;
      return true;
    }
    case Stage::kDone: return true;
  }
  return true;
}

WeightFileReader::WeightFileReader(std::string path) : m_impl(std::make_unique<Impl>()) {
  m_impl->source = std::move(path);
}
WeightFileReader::~WeightFileReader() = default;

bool WeightFileReader::Step() { return m_impl->Step(); }

WeightFile WeightFileReader::Take() {
  if (m_impl->stage != Impl::Stage::kDone) throw std::logic_error("WeightFileReader::Take before the file is read");
  return std::move(m_impl->parser->Parsed());
}

ModelConfig WeightFile::ReadConfig(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw WeightError(path + ": not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw WeightError(path + ": cannot open for reading");
  // The magic, the version, the config's length and at most the longest config.
  std::string head(sizeof kMagic + 8 + kMaxConfigBytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  Reader r(head, head.size(), path);
  ReadHeader(head, &r, path);
  WeightFile w;
  ParseConfig(&r, &w);
  return w.config;
}

WeightFile WeightFile::Parse(const std::string& bytes, const std::string& source) {
  WeightFileReader::Impl parse;
  parse.stage = WeightFileReader::Impl::Stage::kHeader;
  parse.source = source;
  parse.bytes = &bytes;
  parse.budget = UINT64_MAX;
  while (!parse.Step()) {
  }
  return std::move(parse.parser->Parsed());
}

WeightFile WeightFile::Read(const std::string& path) {
  WeightFileReader::Impl read;
  read.source = path;
  read.budget = UINT64_MAX;
  while (!read.Step()) {
  }
  return std::move(read.parser->Parsed());
}

void WeightFile::Write(const std::string& path) const { sim::WriteFileAtomic(path, Serialize()); }

std::string WeightFile::Validate() const {
  const std::string problem = config.Check();
  if (!problem.empty()) return "config: " + problem;
  const std::vector<TensorSpec> specs = ArchitectureTensors(config);
  const std::string arch = std::string(ModelKindName(config.kind)) + "/" + ContextKindName(config.context);
  for (const TensorSpec& s : specs) {
    auto it = tensors.find(s.name);
    if (it == tensors.end()) return "tensor '" + s.name + "' of the " + arch + " architecture is missing";
    if (it->second.shape != s.shape) {
      return "tensor '" + s.name + "' has shape " + ShapeText(it->second.shape) + ", the " + arch +
             " architecture needs " + ShapeText(s.shape);
    }
    const bool variance = s.name.find("running_var") != std::string::npos;
    for (float f : it->second.data) {
      if (!std::isfinite(f)) return "tensor '" + s.name + "' holds a non-finite value";
      if (f < 0 && variance) return "tensor '" + s.name + "' holds a negative variance";
    }
  }
  if (tensors.size() != specs.size()) {
    for (const auto& [name, t] : tensors) {
      bool known = false;
      for (const TensorSpec& s : specs) known |= s.name == name;
      if (!known) return "tensor '" + name + "' is not part of the " + arch + " architecture";
    }
  }
  return "";
}

const Tensor& WeightFile::Get(const std::string& name) const {
  auto it = tensors.find(name);
  if (it == tensors.end()) throw WeightError("weights: tensor '" + name + "' missing");
  return it->second;
}

std::vector<std::pair<std::string, int64_t>> WeightFile::ParameterCounts() const {
  std::vector<std::pair<std::string, int64_t>> out = {{"encoder", 0}, {"decoder", 0}, {"context", 0}};
  int64_t total = 0;
  for (const TensorSpec& s : ArchitectureTensors(config)) {
    if (s.name.find("running_") != std::string::npos) continue;  // statistics, not parameters
    int64_t n = 1;
    for (int64_t d : s.shape) n *= d;
    for (auto& [block, count] : out) {
      if (block == s.block) count += n;
    }
    total += n;
  }
  out.emplace_back("total", total);
  return out;
}

WeightFile WidenDynamic(const WeightFile& w, DynamicKind dynamic) { return WidenDynamic(w, dynamic, w.config.fleet); }

WeightFile WidenDynamic(const WeightFile& w, DynamicKind dynamic, FleetCode fleet) {
  const int from = FeaturesOf(w.config.dynamic).Columns(), to = FeaturesOf(dynamic).Columns();
  if (to < from) {
    throw WeightError(std::string("weights: cannot narrow the dynamic features from ") +
                      DynamicKindName(w.config.dynamic) + " to " + DynamicKindName(dynamic));
  }
  if (fleet != w.config.fleet && w.config.fleet != FleetCode::kNone) {
    throw WeightError(std::string("weights: cannot change the fleet code from ") + FleetCodeName(w.config.fleet) +
                      " to " + FleetCodeName(fleet));
  }
  if (fleet != FleetCode::kNone && w.config.context != ContextKind::kPooled) {
    throw WeightError(std::string("weights: fleet code ") + FleetCodeName(fleet) + " needs the pooled context, not " +
                      ContextKindName(w.config.context));
  }
  const std::string problem = w.Validate();
  if (!problem.empty()) throw WeightError("weights: " + problem);
  WeightFile out;
  out.config = w.config;
  out.trained = w.trained;
  out.config.dynamic = dynamic;
  out.config.fleet = fleet;  // a gained code's map dec.fleet is created below, all zero
  for (const TensorSpec& s : ArchitectureTensors(out.config)) {
    const auto it = w.tensors.find(s.name);
    Tensor t;
    t.shape = s.shape;
    t.data.assign(static_cast<size_t>(t.Size()), 0.0f);
    if (it == w.tensors.end()) {
      // A map the file does not have (no dynamic maps, or a gained fleet code): all 0.
    } else if (it->second.shape == s.shape) {
      t.data = it->second.data;
    } else {
      // A dynamic map [D, F]: each row keeps its `from` leading columns, the new ones 0.
      const Tensor& src = it->second;
      if (src.shape.size() != 2 || src.shape[0] != s.shape[0] || src.shape[1] != from) {
        throw WeightError("weights: tensor '" + s.name + "' has shape " + ShapeText(src.shape) + ", needs " +
                          ShapeText(s.shape));
      }
      for (int64_t r = 0; r < s.shape[0]; ++r) {
        std::copy_n(src.data.begin() + r * from, from, t.data.begin() + r * s.shape[1]);
      }
    }
    out.tensors[s.name] = std::move(t);
  }
  return out;
}

WeightFile Interpolate(const WeightFile& a, const WeightFile& b, double t) {
  if (!(t >= 0.0 && t <= 1.0)) throw WeightError("weights: interpolation weight " + std::to_string(t) + " is not in [0, 1]");
  const DynamicKind dynamic =
      FeaturesOf(a.config.dynamic).Columns() >= FeaturesOf(b.config.dynamic).Columns() ? a.config.dynamic : b.config.dynamic;
  const FleetCode fleet = a.config.fleet != FleetCode::kNone ? a.config.fleet : b.config.fleet;
  WeightFile wa = WidenDynamic(a, dynamic, fleet);
  const WeightFile wb = WidenDynamic(b, dynamic, fleet);
  wa.config.actions = wb.config.actions;  // no tensors: B's (a fine-tuning may change it, as init= allows)
  if (wa.config.ToText() != wb.config.ToText()) {
    // The differing key=value lines, on one line: "model=cam vs model=am, robots=0 vs robots=20".
    auto keys = [](const ModelConfig& c) {
      std::map<std::string, std::string> out;
      std::istringstream in(c.ToText());
      for (std::string line; std::getline(in, line);) out[line.substr(0, line.find('='))] = line;
      return out;
    };
    std::map<std::string, std::string> ka = keys(wa.config), kb = keys(wb.config);
    std::string diff;
    for (const auto& [key, line] : ka) {
      if (kb[key] != line) diff += (diff.empty() ? "" : ", ") + line + " vs " + (kb[key].empty() ? "no " + key : kb[key]);
    }
    for (const auto& [key, line] : kb) {
      if (ka.count(key) == 0 && !line.empty()) diff += (diff.empty() ? "" : ", ") + ("no " + key) + " vs " + line;
    }
    throw WeightError("weights: cannot interpolate between architectures (" + diff + ")");
  }
  WeightFile out = wa;
  // Trained on what both were (unknown if either is).
  out.trained = TrainedRanges{};
  if (a.trained.Recorded() && b.trained.Recorded()) {
    out.trained = {std::min(a.trained.tasksMin, b.trained.tasksMin), std::max(a.trained.tasksMax, b.trained.tasksMax),
                   std::min(a.trained.robotsMin, b.trained.robotsMin), std::max(a.trained.robotsMax, b.trained.robotsMax)};
  }
  const float ta = static_cast<float>(1.0 - t), tb = static_cast<float>(t);
  for (auto& [name, tensor] : out.tensors) {
    const std::vector<float>& y = wb.tensors.at(name).data;
    for (size_t i = 0; i < tensor.data.size(); ++i) tensor.data[i] = ta * tensor.data[i] + tb * y[i];
  }
  const std::string problem = out.Validate();
  if (!problem.empty()) throw WeightError("weights: interpolated file: " + problem);
  return out;
}

}  // namespace mrta::infer

// [SECTION] Grids, [SECTION] The scenario (generator reference or quantized),
// [SECTION] The rest of the body, [SECTION] The envelope ("#v1." + base64url of version,
// length, body, CRC-32), [SECTION] Decoding
#include "share/share_link.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "mrta/sim/generators.h"
#include "share/share_bytes.h"

namespace mrta::share {

namespace {

using bytes::Corrupted;

/// Bits of the body's first byte.
enum Flag : uint32_t {
  kGenerated = 1u << 0,    // the scenario is a generator reference, else quantized
  kHasPolicy = 1u << 1,
  kHasTime = 1u << 2,
  kHasView = 1u << 3,
  kAuthorsRules = 1u << 4, // sim::RuleSet::kAuthorsCode, else kPaper
  kHasName = 1u << 5,      // quantized form: a name follows
  kDynamic = 1u << 6,      // a dynamic mission: the generator's dynamic spec, or releases and losses
  kAllFlags = (1u << 7) - 1,
};

/// Largest deadline field: quantized deadlines below 2^53 are exact doubles.
constexpr int kMaxDeadlineBits = 53;
/// Zoom as a whole number of 1/64 octaves, within 2^-30 ... 2^30.
constexpr double kZoomStepsPerOctave = 64;
constexpr int64_t kMaxZoomSteps = 30 * 64;
constexpr size_t kMaxPolicyName = 32;

[[noreturn]] void Refuse(const std::string& why) { throw std::invalid_argument("share link: " + why); }

// [SECTION] Grids

uint32_t ToGrid(double xKm, double sideKm, double steps) {
  return static_cast<uint32_t>(std::clamp(std::round(xKm / sideKm * steps), 0.0, steps));
}

double FromGrid(double q, double sideKm, double steps) { return q == steps ? sideKm : sideKm * q / steps; }

/// On the grid but, for a point that must be inside the area, never past its edge.
double FromGridInside(uint64_t q, double sideKm, double steps) {
  return std::min(sideKm, FromGrid(static_cast<double>(q), sideKm, steps));
}

uint64_t ToTimeSteps(double h, double stepH) { return static_cast<uint64_t>(std::round(h / stepH)); }

int BitsFor(uint64_t v) {
  int bits = 1;
  while (bits < 64 && (v >> bits) != 0) ++bits;
  return bits;
}

// [SECTION] The scenario

void WriteAreaAndFleet(bytes::Writer& w, const sim::Scenario& s) {
  w.Number(s.widthKm), w.Number(s.heightKm);
  w.Varint(static_cast<uint64_t>(s.fleet.robots)), w.Varint(static_cast<uint64_t>(s.fleet.capacity));
  w.Number(s.fleet.rangeKm), w.Number(s.fleet.speedKmh);
}

void ReadAreaAndFleet(bytes::Reader& r, sim::Scenario* s) {
  s->widthKm = r.Number("area width");
  s->heightKm = r.Number("area height");
  s->fleet.robots = static_cast<int>(r.Bounded(sim::kMaxRobots, "fleet size"));
  s->fleet.capacity = static_cast<int>(r.Bounded(0x7FFFFFFF, "capacity"));
  s->fleet.rangeKm = r.Number("range");
  s->fleet.speedKmh = r.Number("speed");
}

int GeneratorCode(const std::string& name) {
  const std::vector<std::string> names = sim::GeneratorNames();
  return static_cast<int>(std::find(names.begin(), names.end(), name) - names.begin());
}

void WriteGenerated(bytes::Writer& w, const sim::Scenario& s, const sim::GeneratorSpec& spec, int index) {
  w.U8(static_cast<uint32_t>(GeneratorCode(spec.generator)));
  w.Varint(static_cast<uint64_t>(spec.tasks)), w.Varint(spec.seed), w.Varint(static_cast<uint64_t>(index));
  if (spec.generator == "authors") w.Varint(static_cast<uint64_t>(spec.count));
  WriteAreaAndFleet(w, s);
  if (!spec.dynamic.Static()) {  // the dynamic variant: percent known at the start, losses per mission
    w.Varint(static_cast<uint64_t>(std::lround(spec.dynamic.knownShare * 100)));
    w.Number(spec.dynamic.lossesPerMission);
  }
}

sim::Scenario ReadGenerated(bytes::Reader& r, int* datasetSize, bool dynamic) {
  const std::vector<std::string> names = sim::GeneratorNames();
  sim::GeneratorSpec spec;
  spec.generator = names[r.Bounded(names.size() - 1, "generator")];
  spec.tasks = static_cast<int>(r.Bounded(sim::kMaxTasks, "task count"));
  spec.seed = r.Varint();
  const int64_t index = static_cast<int64_t>(r.Bounded(kMaxGeneratedTasks, "scenario index"));
  const bool authors = spec.generator == "authors";
  const int64_t count = authors ? static_cast<int64_t>(r.Bounded(kMaxGeneratedTasks, "set size")) : index + 1;
  sim::Scenario shape;
  ReadAreaAndFleet(r, &shape);
  if (dynamic) {
    spec.dynamic.knownShare = static_cast<double>(r.Bounded(100, "percent known")) / 100.0;
    spec.dynamic.lossesPerMission = r.Number("losses per mission");
    if (!(spec.dynamic.lossesPerMission >= 0 && spec.dynamic.lossesPerMission <= 1e6) || spec.dynamic.Static()) {
      Corrupted("the dynamic variant");
    }
  }
  if (spec.tasks < 1 || index >= count) Corrupted("the generator reference names no scenario");
  if (count * spec.tasks > kMaxGeneratedTasks) {
    Refuse("the generator reference asks for " + std::to_string(count * spec.tasks) + " tasks (at most " +
           std::to_string(kMaxGeneratedTasks) + ")");
  }
  spec.count = static_cast<int>(count);
  spec.fleet = shape.fleet;
  spec.widthKm = shape.widthKm, spec.heightKm = shape.heightKm;
  // The area and fleet the generator copies must be valid before it runs on them.
  shape.depotX = shape.depotY = 0;
  shape.tasks.push_back({0, 0, 1});
  if (sim::HasErrors(sim::Validate(shape))) Refuse("the generator reference has an invalid area or fleet");
  *datasetSize = authors ? spec.count : 0;
  return sim::Generate(spec)[static_cast<size_t>(index)];
}

std::string CutName(const std::string& name) {
  std::string out = name.substr(0, std::min<size_t>(name.size(), kMaxNameBytes));
  // Back to a UTF-8 boundary, and no control characters.
  if (out.size() < name.size()) {
    while (!out.empty() && (static_cast<unsigned char>(name[out.size()]) & 0xC0) == 0x80) out.pop_back();
  }
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F) c = '?';
  }
  return out;
}

void WriteQuantized(bytes::Writer& w, const sim::Scenario& s, Grid grid) {
  if (const std::string name = CutName(s.name); !name.empty()) w.String(name);
  WriteAreaAndFleet(w, s);
  const double steps = grid.Steps(), stepH = grid.DeadlineStepH();
  std::vector<uint64_t> deadlines;
  uint64_t latest = 1;
  for (const sim::Task& t : s.tasks) {
    const double q = std::round(t.deadlineH / stepH);
    if (q >= 0x1p53) Refuse("a deadline is too large to share (" + std::to_string(t.deadlineH) + " h)");
    deadlines.push_back(std::max<uint64_t>(1, static_cast<uint64_t>(q)));
    latest = std::max(latest, deadlines.back());
  }
  const int deadlineBits = BitsFor(latest);
  w.U8(static_cast<uint32_t>(grid.bits));
  w.Varint(s.tasks.size());
  w.U8(static_cast<uint32_t>(deadlineBits));
  bytes::BitWriter bits;
  bits.Put(ToGrid(s.depotX, s.widthKm, steps), grid.bits);
  bits.Put(ToGrid(s.depotY, s.heightKm, steps), grid.bits);
  for (size_t i = 0; i < s.tasks.size(); ++i) {
    bits.Put(ToGrid(s.tasks[i].x, s.widthKm, steps), grid.bits);
    bits.Put(ToGrid(s.tasks[i].y, s.heightKm, steps), grid.bits);
    bits.Put(deadlines[i], deadlineBits);
  }
  w.Bytes(bits.Finish());
  if (!s.Dynamic()) return;
  // Dynamic missions: a bit per task (reported later, else known at the start), then the
  // later ones' releases on the deadline grid, kept before their deadline's step, then the
  // losses (robot, time on the same grid).
  std::vector<uint64_t> released(s.tasks.size());
  for (size_t i = 0; i < s.tasks.size(); ++i) {
    released[i] = std::min<uint64_t>(ToTimeSteps(s.tasks[i].releaseH, stepH), deadlines[i] - 1);
  }
  bytes::BitWriter reported, releases;
  for (uint64_t q : released) {
    reported.Put(q > 0, 1);
    if (q > 0) releases.Put(q, deadlineBits);
  }
  w.Bytes(reported.Finish());
  w.Bytes(releases.Finish());
  w.Varint(s.losses.size());
  for (const sim::Loss& l : s.losses) {
    w.Varint(static_cast<uint64_t>(l.robot));
    w.Varint(ToTimeSteps(l.timeH, stepH));
  }
}

sim::Scenario ReadQuantized(bytes::Reader& r, bool hasName, bool dynamic, Grid* grid) {
  sim::Scenario s;
  if (hasName) {
    s.name = r.String(kMaxNameBytes, "name");
    for (char c : s.name) {
      if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F) Corrupted("the name holds a control character");
    }
  }
  ReadAreaAndFleet(r, &s);
  grid->bits = static_cast<int>(r.U8());
  if (grid->bits < kMinGridBits || grid->bits > kMaxGridBits) Corrupted("grid of " + std::to_string(grid->bits) + " bits");
  const int p = grid->bits;
  const double steps = grid->Steps(), stepH = grid->DeadlineStepH();
  const uint64_t n = r.Bounded(sim::kMaxTasks, "task count");
  const int deadlineBits = static_cast<int>(r.U8());
  if (deadlineBits < 1 || deadlineBits > kMaxDeadlineBits) Corrupted("deadline width " + std::to_string(deadlineBits));
  const uint64_t packedBits = 2 * p + n * static_cast<uint64_t>(2 * p + deadlineBits);
  bytes::BitReader bits(r.Take((packedBits + 7) / 8, "the task list"));
  s.depotX = FromGridInside(bits.Get(p), s.widthKm, steps);
  s.depotY = FromGridInside(bits.Get(p), s.heightKm, steps);
  s.tasks.resize(n);
  for (sim::Task& t : s.tasks) {
    t.x = FromGridInside(bits.Get(p), s.widthKm, steps);
    t.y = FromGridInside(bits.Get(p), s.heightKm, steps);
    t.deadlineH = static_cast<double>(bits.Get(deadlineBits)) * stepH;
  }
  if (!bits.PaddingIsZero()) Corrupted("stray bits after the last task");
  if (!dynamic) return s;
  bytes::BitReader reported(r.Take((n + 7) / 8, "the reported tasks"));
  std::vector<sim::Task*> later;
  for (sim::Task& t : s.tasks) {
    if (reported.Get(1)) later.push_back(&t);
  }
  if (!reported.PaddingIsZero()) Corrupted("stray bits after the last reported task");
  bytes::BitReader releases(r.Take((later.size() * static_cast<uint64_t>(deadlineBits) + 7) / 8, "the releases"));
  for (sim::Task* t : later) t->releaseH = static_cast<double>(releases.Get(deadlineBits)) * stepH;
  if (!releases.PaddingIsZero()) Corrupted("stray bits after the last release");
  const uint64_t losses = r.Bounded(static_cast<uint64_t>(s.fleet.robots), "loss count");
  for (uint64_t i = 0; i < losses; ++i) {
    sim::Loss l;
    l.robot = static_cast<int>(r.Bounded(static_cast<uint64_t>(s.fleet.robots), "lost robot"));
    l.timeH = static_cast<double>(r.Bounded(1ull << 52, "loss time")) * stepH;
    s.losses.push_back(l);
  }
  if (!s.Dynamic()) Corrupted("a dynamic mission with neither releases nor losses");
  return s;
}

// [SECTION] The rest of the body

void WritePolicy(bytes::Writer& w, const SharedPolicy& p) {
  w.String(p.name);
  const bool network = p.IsNetwork();
  const uint32_t decode = network ? static_cast<uint32_t>(p.decode) : 0;
  const uint32_t actions = network ? static_cast<uint32_t>(p.actions) : 0;
  const bool fingerprint = network && p.weightsFingerprint != 0;
  w.U8(decode | actions << 2 | (fingerprint ? 1u << 4 : 0));
  if (decode == static_cast<uint32_t>(SharedPolicy::Decode::kBestOf)) w.Varint(static_cast<uint64_t>(p.samples));
  if (decode != 0) w.Number(p.temperature);
  if (fingerprint) w.U32(p.weightsFingerprint);
}

SharedPolicy ReadPolicy(bytes::Reader& r) {
  SharedPolicy p;
  p.name = r.String(kMaxPolicyName, "policy name");
  const std::vector<std::string> known = ShareablePolicyNames();
  if (std::find(known.begin(), known.end(), p.name) == known.end()) {
    std::string list;
    for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
    Refuse("unknown policy '" + CutName(p.name) + "' (this MRTA Studio knows " + list + ")");
  }
  const uint32_t options = r.U8();
  const uint32_t decode = options & 3, actions = (options >> 2) & 3;
  if (decode > 2 || actions > 2 || (options >> 5) != 0 || (!p.IsNetwork() && options != 0)) {
    Corrupted("policy options " + std::to_string(options));
  }
  p.decode = static_cast<SharedPolicy::Decode>(decode);
  p.actions = static_cast<SharedPolicy::Actions>(actions);
  if (p.decode == SharedPolicy::Decode::kBestOf) p.samples = static_cast<int>(r.Bounded(100000, "best-of-K samples"));
  if (p.decode == SharedPolicy::Decode::kBestOf && p.samples < 1) Corrupted("best-of-0");
  if (decode != 0) p.temperature = r.Number("temperature");
  if (decode != 0 && !(p.temperature > 0)) Corrupted("temperature must be > 0");
  if (options & (1u << 4)) p.weightsFingerprint = r.U32();
  return p;
}

void CheckEncodable(const SharedMission& m) {
  for (const sim::ScenarioIssue& issue : sim::Validate(m.scenario)) {
    if (issue.severity == sim::ScenarioIssue::Severity::kError) {
      Refuse("cannot share an invalid scenario: " + issue.field + ": " + issue.message);
    }
  }
  if (!m.policy.name.empty()) {
    const std::vector<std::string> known = ShareablePolicyNames();
    if (std::find(known.begin(), known.end(), m.policy.name) == known.end()) Refuse("unknown policy '" + m.policy.name + "'");
    if (m.policy.IsNetwork() && !(m.policy.temperature > 0 && std::isfinite(m.policy.temperature))) {
      Refuse("the policy's temperature must be > 0");
    }
    if (m.policy.IsNetwork() && (m.policy.samples < 1 || m.policy.samples > 100000)) Refuse("best-of-K needs 1 <= K <= 100000");
  }
  if (m.timeH && !(*m.timeH >= 0 && *m.timeH < 1e9)) Refuse("the playback time must be >= 0 hours");
  if (m.grid.bits < kMinGridBits || m.grid.bits > kMaxGridBits) {
    Refuse("a grid of " + std::to_string(m.grid.bits) + " bits (" + std::to_string(kMinGridBits) + " ... " +
           std::to_string(kMaxGridBits) + ")");
  }
  if (m.view && !(m.view->zoom > 0 && std::isfinite(m.view->zoom) && std::isfinite(m.view->centerXKm) &&
                  std::isfinite(m.view->centerYKm))) {
    Refuse("the view needs a finite centre and a zoom > 0");
  }
}

/// A view centre on the area's grid, which it may leave (a map panned off the area), within 2^40 steps.
int64_t ViewSteps(double xKm, double sideKm) {
  constexpr double kFar = 1099511627776.0;
  return static_cast<int64_t>(std::clamp(std::round(xKm / sideKm * kViewGridSteps), -kFar, kFar));
}

int64_t ZoomSteps(double zoom) {
  return std::clamp<int64_t>(std::llround(std::log2(zoom) * kZoomStepsPerOctave), -kMaxZoomSteps, kMaxZoomSteps);
}

/// "v1." ... or nothing: the version of the text after the '#', and where the payload starts.
int ParseVersion(const std::string& fragment, size_t* payloadAt) {
  size_t i = 1;
  while (i < fragment.size() && i < 10 && fragment[i] >= '0' && fragment[i] <= '9') ++i;
  if (fragment.empty() || fragment[0] != 'v' || i == 1 || i >= fragment.size() || fragment[i] != '.') {
    const std::string shown = fragment.substr(0, 24) + (fragment.size() > 24 ? "..." : "");
    Refuse("not an MRTA Studio share link (expected '#v" + std::to_string(kFormatVersion) + ".' and the mission, got '" +
           CutName(shown) + "')");
  }
  *payloadAt = i + 1;
  return std::stoi(fragment.substr(1, i - 1));
}

}  // namespace

bool GeneratedFrom(const sim::Scenario& scenario, int datasetSize, sim::GeneratorSpec* spec, int* index) {
  sim::GeneratorSpec g;
  int tasks = 0, i = 0;
  if (!sim::ParseGeneratedName(scenario.name, &g.generator, &tasks, &g.seed, &i, &g.dynamic)) return false;
  if (tasks != scenario.NumTasks() || i < 0 || tasks < 1) return false;
  g.tasks = tasks;
  g.fleet = scenario.fleet;
  g.widthKm = scenario.widthKm, g.heightKm = scenario.heightKm;
  // The authors' scenarios depend on the set's size; the others only on (seed, index).
  std::vector<int64_t> counts{i + 1};
  if (g.generator == "authors") counts = {datasetSize, 100, i + 1};
  for (size_t c = 0; c < counts.size(); ++c) {
    const int64_t count = counts[c];
    const bool tried = std::find(counts.begin(), counts.begin() + c, count) != counts.begin() + c;
    if (tried || count <= i || count * tasks > kMaxGeneratedTasks) continue;
    g.count = static_cast<int>(count);
    const sim::Scenario again = sim::Generate(g)[static_cast<size_t>(i)];
    const sim::Fleet &fa = again.fleet, &fb = scenario.fleet;
    bool same = again.name == scenario.name && again.widthKm == scenario.widthKm &&
                again.heightKm == scenario.heightKm && again.depotX == scenario.depotX &&
                again.depotY == scenario.depotY && fa.robots == fb.robots && fa.capacity == fb.capacity &&
                fa.rangeKm == fb.rangeKm && fa.speedKmh == fb.speedKmh && again.NumTasks() == tasks;
    for (int k = 0; same && k < tasks; ++k) {
      const sim::Task &a = again.tasks[k], &b = scenario.tasks[k];
      same = a.x == b.x && a.y == b.y && a.deadlineH == b.deadlineH && a.releaseH == b.releaseH;
    }
    same = same && again.losses.size() == scenario.losses.size();
    for (size_t l = 0; same && l < again.losses.size(); ++l) {
      same = again.losses[l].robot == scenario.losses[l].robot && again.losses[l].timeH == scenario.losses[l].timeH;
    }
    if (same) {
      *spec = g;
      *index = i;
      return true;
    }
  }
  return false;
}

ScenarioForm FormOf(const SharedMission& mission) {
  sim::GeneratorSpec spec;
  int index = 0;
  return GeneratedFrom(mission.scenario, mission.datasetSize, &spec, &index) ? ScenarioForm::kGenerated
                                                                              : ScenarioForm::kQuantized;
}

// [SECTION] The envelope

std::string EncodeShareLink(const SharedMission& m) {
  CheckEncodable(m);
  sim::GeneratorSpec spec;
  int index = 0;
  const bool generated = GeneratedFrom(m.scenario, m.datasetSize, &spec, &index);
  uint32_t flags = generated ? kGenerated : CutName(m.scenario.name).empty() ? 0u : kHasName;
  if (m.scenario.Dynamic()) flags |= kDynamic;
  if (!m.policy.name.empty()) flags |= kHasPolicy;
  if (m.timeH) flags |= kHasTime;
  if (m.view) flags |= kHasView;
  if (m.rules == sim::RuleSet::kAuthorsCode) flags |= kAuthorsRules;

  bytes::Writer body;
  body.U8(flags);
  if (generated) WriteGenerated(body, m.scenario, spec, index);
  else WriteQuantized(body, m.scenario, m.grid);
  body.Varint(m.seed);
  if (flags & kHasPolicy) WritePolicy(body, m.policy);
  if (m.timeH) body.Varint(ToTimeSteps(*m.timeH, kPlaybackStepH));
  if (m.view) {
    body.SignedVarint(ViewSteps(m.view->centerXKm, m.scenario.widthKm));
    body.SignedVarint(ViewSteps(m.view->centerYKm, m.scenario.heightKm));
    body.SignedVarint(ZoomSteps(m.view->zoom));
  }

  bytes::Writer record;
  record.U8(kFormatVersion);
  record.Varint(body.data().size());
  record.Bytes(body.data());
  record.U32(bytes::Crc32(record.data()));
  return "#v" + std::to_string(kFormatVersion) + "." + bytes::Base64UrlEncode(record.data());
}

namespace {

/// The body of a link's record, its envelope checked: the version, the length (a link
/// cut short says so before anything else), the base64url spelling and the checksum.
std::string BodyOf(const std::string& link) {
  // The fragment: after the '#' if there is one, without surrounding white space.
  const size_t first = link.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) Refuse("empty (expected a link such as index.html#v1.…)");
  const size_t last = link.find_last_not_of(" \t\r\n");
  std::string fragment = link.substr(first, last - first + 1);
  if (const size_t hash = fragment.find('#'); hash != std::string::npos) fragment = fragment.substr(hash + 1);
  size_t payloadAt = 0;
  const int version = ParseVersion(fragment, &payloadAt);
  if (version > kFormatVersion) {
    Refuse("made by a newer MRTA Studio (format v" + std::to_string(version) + "; this one reads v" +
           std::to_string(kFormatVersion) + ")");
  }
  if (version != kFormatVersion) Refuse("unknown format v" + std::to_string(version) + " (this MRTA Studio reads v1)");

  bool canonical = true;
  const std::string record = bytes::Base64UrlDecode(fragment.substr(payloadAt), &canonical);
  if (!record.empty() && static_cast<unsigned char>(record[0]) != kFormatVersion) {
    Corrupted("its version byte does not say v1");
  }
  constexpr uint64_t kUnknown = ~0ull >> 8;  // a length cut off itself
  uint64_t bodyBytes = record.size() < 2 ? kUnknown : 0;
  size_t bodyAt = 1;
  for (int shift = 0; bodyAt < record.size() && shift < 35; shift += 7) {
    const unsigned char b = static_cast<unsigned char>(record[bodyAt++]);
    bodyBytes |= static_cast<uint64_t>(b & 0x7F) << shift;
    if (!(b & 0x80)) break;
    if (bodyAt == record.size()) bodyBytes = kUnknown;
  }
  const uint64_t expected = bodyAt + bodyBytes + 4;
  if (record.size() < expected) {
    Refuse("truncated (" + std::to_string(record.size()) +
           (bodyBytes == kUnknown ? std::string() : " of its " + std::to_string(expected)) +
           " bytes; was the link cut short?)");
  }
  if (record.size() > expected) Corrupted(std::to_string(record.size() - expected) + " bytes too many");
  if (!canonical) Corrupted("its last character was altered");
  const size_t crcAt = bodyAt + bodyBytes;
  bytes::Reader crc(record, crcAt, record.size());
  if (crc.U32() != bytes::Crc32(record.substr(0, crcAt))) Corrupted("checksum mismatch; was the link altered?");
  return record.substr(bodyAt, bodyBytes);
}

}  // namespace

// [SECTION] Decoding

SharedMission DecodeShareLink(const std::string& link) {
  const std::string body = BodyOf(link);
  SharedMission m;
  bytes::Reader r(body, 0, body.size());
  const uint32_t flags = r.U8();
  if (flags & ~static_cast<uint32_t>(kAllFlags) || ((flags & kGenerated) && (flags & kHasName))) {
    Corrupted("flags " + std::to_string(flags));
  }
  const bool dynamic = flags & kDynamic;
  m.scenario = (flags & kGenerated) ? ReadGenerated(r, &m.datasetSize, dynamic)
                                    : ReadQuantized(r, flags & kHasName, dynamic, &m.grid);
  m.rules = (flags & kAuthorsRules) ? sim::RuleSet::kAuthorsCode : sim::RuleSet::kPaper;
  m.seed = r.Varint();
  if (flags & kHasPolicy) m.policy = ReadPolicy(r);
  if (flags & kHasTime) m.timeH = static_cast<double>(r.Bounded(1ull << 52, "playback time")) * kPlaybackStepH;
  if (flags & kHasView) {
    SharedView v;
    v.centerXKm = FromGrid(static_cast<double>(r.SignedVarint()), m.scenario.widthKm, kViewGridSteps);
    v.centerYKm = FromGrid(static_cast<double>(r.SignedVarint()), m.scenario.heightKm, kViewGridSteps);
    const int64_t zoom = r.SignedVarint();
    if (zoom < -kMaxZoomSteps || zoom > kMaxZoomSteps) Corrupted("zoom");
    v.zoom = std::exp2(static_cast<double>(zoom) / kZoomStepsPerOctave);
    m.view = v;
  }
  if (r.Left() != 0) Corrupted(std::to_string(r.Left()) + " unread bytes");
  for (const sim::ScenarioIssue& issue : sim::Validate(m.scenario)) {
    if (issue.severity == sim::ScenarioIssue::Severity::kError) {
      Refuse("its scenario is invalid: " + issue.field + ": " + issue.message);
    }
  }
  return m;
}

}  // namespace mrta::share

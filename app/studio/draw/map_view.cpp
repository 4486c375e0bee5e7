#include "draw/map_view.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "platform/gl.h"

namespace mrta::studio {

namespace colors {

ImU32 Deadline(double deadlineH, double minH, double maxH) {
  // Matplotlib's plasma, sampled at nine points.
  static const float kRamp[9][3] = {{13, 8, 135},   {75, 3, 161},   {125, 3, 168},  {168, 34, 150}, {203, 70, 121},
                                    {229, 107, 93}, {248, 148, 65}, {253, 195, 40}, {240, 249, 33}};
  const double span = maxH - minH;
  double u = span > 1e-12 ? (deadlineH - minH) / span : 0.5;
  u = std::clamp(u, 0.0, 1.0) * 8.0;
  const int i = std::min(7, static_cast<int>(u));
  const float f = static_cast<float>(u - i);
  auto mix = [&](int c) { return static_cast<int>(kRamp[i][c] + f * (kRamp[i + 1][c] - kRamp[i][c]) + 0.5f); };
  return IM_COL32(mix(0), mix(1), mix(2), 255);
}

ImU32 Uav(int robot) {
  // Golden-angle hues at full saturation, value alternating slightly.
  const float h = std::fmod(0.61803398875f * static_cast<float>(robot) + 0.12f, 1.0f);
  float r, g, b;
  ImGui::ColorConvertHSVtoRGB(h, 0.85f, robot % 2 ? 0.95f : 1.0f, r, g, b);
  return ImGui::ColorConvertFloat4ToU32(ImVec4(r, g, b, 1.0f));
}

}  // namespace colors

namespace {

/// Legs before the current one that a UAV's trail shows (fading), tours toggle off.
constexpr int kTrailLegs = 3;
/// Above this many tasks, tasks that share a cell of the screen are drawn as one marker.
constexpr int kAggregateAbove = 2000;

uint64_t Mix(uint64_t x) {
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdull;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ull;
  x ^= x >> 33;
  return x;
}

/// Value noise on an integer lattice with smooth interpolation, in [0, 1].
double Noise(uint64_t seed, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  auto at = [&](int64_t a, int64_t b) {
    return (Mix(seed ^ Mix(static_cast<uint64_t>(a) * 0x9E3779B97F4A7C15ull + static_cast<uint64_t>(b))) >> 11) *
           (1.0 / 9007199254740992.0);
  };
  const double u = x - fx, v = y - fy;
  const double su = u * u * (3 - 2 * u), sv = v * v * (3 - 2 * v);
  const double a = at(ix, iy), b = at(ix + 1, iy), c = at(ix, iy + 1), d = at(ix + 1, iy + 1);
  return (a + (b - a) * su) + ((c + (d - c) * su) - (a + (b - a) * su)) * sv;
}

double Fbm(uint64_t seed, double x, double y, int octaves) {
  double sum = 0, amp = 0.5, norm = 0;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * Noise(seed + o * 7919, x, y);
    norm += amp;
    amp *= 0.5;
    x *= 2.03;
    y *= 2.03;
  }
  return sum / norm;
}

double PolylineDistance(const std::vector<double>& px, const std::vector<double>& py, double x, double y) {
  double best = 1e300;
  for (size_t i = 0; i + 1 < px.size(); ++i) {
    const double ax = px[i], ay = py[i], bx = px[i + 1] - ax, by = py[i + 1] - ay;
    const double len2 = bx * bx + by * by;
    const double u = len2 > 0 ? std::clamp(((x - ax) * bx + (y - ay) * by) / len2, 0.0, 1.0) : 0.0;
    const double dx = x - ax - u * bx, dy = y - ay - u * by;
    best = std::min(best, dx * dx + dy * dy);
  }
  return std::sqrt(best);
}

struct Rgb {
  double r, g, b;
};
Rgb Lerp(Rgb a, Rgb b, double t) { return {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t}; }

uint32_t Pack(Rgb c) {
  auto q = [](double v) { return static_cast<uint32_t>(std::clamp(v, 0.0, 255.0) + 0.5); };
  return q(c.r) | (q(c.g) << 8) | (q(c.b) << 16) | (255u << 24);
}

void AddDashedLine(ImDrawList* dl, ImVec2 a, ImVec2 b, ImU32 col, float thickness, float dash, float gap) {
  // Nothing to draw for a leg entirely outside the clip rectangle (zoomed in).
  const ImVec4 clip = dl->_ClipRectStack.back();
  if (std::max(a.x, b.x) < clip.x || std::min(a.x, b.x) > clip.z || std::max(a.y, b.y) < clip.y ||
      std::min(a.y, b.y) > clip.w) {
    return;
  }
  const float dx = b.x - a.x, dy = b.y - a.y;
  const float len = std::sqrt(dx * dx + dy * dy);
  if (len < 1e-3f) return;
  const float ux = dx / len, uy = dy / len;
  for (float s = 0; s < len; s += dash + gap) {
    const float e = std::min(len, s + dash);
    dl->AddLine(ImVec2(a.x + ux * s, a.y + uy * s), ImVec2(a.x + ux * e, a.y + uy * e), col, thickness);
  }
}

ImU32 WithAlpha(ImU32 c, int alpha) { return (c & 0x00FFFFFFu) | (static_cast<ImU32>(alpha) << 24); }

/// A ring of eight dashes around `c`: a marker that stands for something not yet known.
void AddDashedCircle(ImDrawList* dl, ImVec2 c, float radius, ImU32 col) {
  constexpr int kDashes = 8;
  constexpr float kTwoPi = 6.2831853f;
  for (int k = 0; k < kDashes; ++k) {
    const float a0 = kTwoPi * k / kDashes, a1 = a0 + kTwoPi / kDashes * 0.55f;
    dl->PathArcTo(c, radius, a0, a1, 4);
    dl->PathStroke(col, 0, 1.2f);
  }
}

const char* StateName(sim::TaskState s) {
  switch (s) {
    case sim::TaskState::kAssigned: return "assigned";
    case sim::TaskState::kCompleted: return "completed";
    case sim::TaskState::kMissed: return "missed";
    default: return "pending";
  }
}

}  // namespace

Terrain BeginTerrain(const sim::Scenario& scenario, int maxPixels) {
  Terrain t;
  const double w = scenario.widthKm, h = scenario.heightKm;
  const double longer = std::max(w, h);
  t.width = std::max(16, static_cast<int>(maxPixels * w / longer));
  t.height = std::max(16, static_cast<int>(maxPixels * h / longer));
  t.rgba.resize(static_cast<size_t>(t.width) * t.height);

  // The flood generator's river, when the scenario's name says where it came from.
  std::string generator;
  int tasks = 0, index = 0;
  uint64_t genSeed = 0;
  if (sim::ParseGeneratedName(scenario.name, &generator, &tasks, &genSeed, &index) && generator == "flood") {
    sim::GeneratorSpec spec;
    spec.generator = generator;
    spec.tasks = tasks;
    spec.seed = genSeed;
    spec.widthKm = w;
    spec.heightKm = h;
    const sim::FloodGeography g = sim::FloodRiver(spec, index);
    t.riverX = g.riverX;
    t.riverY = g.riverY;
    t.plainKm = g.plainKm;
  }
  return t;
}

void PaintTerrainRows(const sim::Scenario& scenario, uint64_t seed, int first, int count, Terrain* terrain) {
  Terrain& t = *terrain;
  const double w = scenario.widthKm, h = scenario.heightKm;
  const double longer = std::max(w, h);
  const double plainKm = t.plainKm;
  const bool river = !t.riverX.empty();
  const Rgb lowLand{170, 196, 126}, highLand{104, 142, 84}, hill{150, 150, 110};
  const Rgb deep{38, 92, 160}, shallow{112, 164, 196}, mud{150, 160, 135};
  const double cell = longer / 5.0;  // relief features of about a fifth of the area
  for (int py = std::max(0, first); py < std::min(t.height, first + count); ++py) {
    const double y = h * (1.0 - (py + 0.5) / t.height);
    for (int px = 0; px < t.width; ++px) {
      const double x = w * (px + 0.5) / t.width;
      const double e = Fbm(seed, x / cell, y / cell, 5);
      const double ex = Fbm(seed, (x + 0.004 * longer) / cell, y / cell, 5);
      const double ey = Fbm(seed, x / cell, (y + 0.004 * longer) / cell, 5);
      // Land: green lowlands to darker hills, lit from the north-west.
      Rgb c = Lerp(lowLand, highLand, std::clamp((e - 0.3) / 0.45, 0.0, 1.0));
      if (e > 0.68) c = Lerp(c, hill, std::clamp((e - 0.68) / 0.2, 0.0, 1.0));
      const double shade = std::clamp(1.0 + 18.0 * ((ex - e) - (ey - e)), 0.8, 1.2);
      c = {c.r * shade, c.g * shade, c.b * shade};
      const double ripple = Fbm(seed + 99, x / (cell * 0.25), y / (cell * 0.25), 3);
      if (river) {
        const double d = PolylineDistance(t.riverX, t.riverY, x, y);
        const double bank = (0.012 + 0.01 * ripple) * longer;
        // The flood plain: standing water thinning out towards its edge.
        const double plainEdge = plainKm * (0.75 + 0.5 * ripple);
        if (d < plainEdge) {
          const double wet = 1.0 - d / plainEdge;
          c = Lerp(c, Lerp(mud, shallow, std::clamp(wet * 1.6, 0.0, 1.0)), std::clamp(0.35 + 0.65 * wet, 0.0, 0.9));
        }
        if (d < bank) c = Lerp(shallow, deep, std::clamp(1.0 - d / bank + 0.3, 0.0, 1.0));
      } else {
        const double pond = Fbm(seed + 4242, x / (cell * 0.6), y / (cell * 0.6), 4);
        if (pond > 0.7) c = Lerp(shallow, deep, std::clamp((pond - 0.7) / 0.08, 0.0, 1.0));
      }
      t.rgba[static_cast<size_t>(py) * t.width + px] = Pack(c);
    }
  }
}

Terrain MakeTerrain(const sim::Scenario& scenario, uint64_t seed, int maxPixels) {
  Terrain t = BeginTerrain(scenario, maxPixels);
  PaintTerrainRows(scenario, seed, 0, t.height, &t);
  return t;
}

void MapView::SetCanvas(ImVec2 origin, ImVec2 size) {
  m_origin = origin;
  m_size = ImVec2(std::max(1.0f, size.x), std::max(1.0f, size.y));
}

void MapView::Fit(double widthKm, double heightKm) {
  const double margin = 0.06;
  const ImVec2 a = FrameMin(), b = FrameMax();
  const double fw = b.x - a.x, fh = b.y - a.y;
  m_pxPerKm = std::min(fw / (widthKm * (1 + 2 * margin)), fh / (heightKm * (1 + 2 * margin)));
  // Centre the area in the frame: the canvas centre maps to the world point that puts
  // the area's centre at the frame's centre.
  m_centerX = widthKm / 2 - ((a.x + b.x) / 2 - (m_origin.x + m_size.x / 2)) / m_pxPerKm;
  m_centerY = heightKm / 2 + ((a.y + b.y) / 2 - (m_origin.y + m_size.y / 2)) / m_pxPerKm;
  m_fitted = true;
}

ImVec2 MapView::FrameMin() const {
  return m_frameMax.x > m_frameMin.x ? m_frameMin : m_origin;
}

ImVec2 MapView::FrameMax() const {
  return m_frameMax.x > m_frameMin.x ? m_frameMax : ImVec2(m_origin.x + m_size.x, m_origin.y + m_size.y);
}

void MapView::ZoomAbout(ImVec2 screen, float factor) {
  double wx, wy;
  ToWorld(screen, &wx, &wy);
  m_pxPerKm = std::clamp(m_pxPerKm * factor, 5.0, 2e6);
  // Keep (wx, wy) under the cursor.
  m_centerX = wx - (screen.x - (m_origin.x + m_size.x / 2)) / m_pxPerKm;
  m_centerY = wy + (screen.y - (m_origin.y + m_size.y / 2)) / m_pxPerKm;
}

void MapView::Pan(ImVec2 deltaPx) {
  m_centerX -= deltaPx.x / m_pxPerKm;
  m_centerY += deltaPx.y / m_pxPerKm;
}

void MapView::CenterOn(double xKm, double yKm) {
  m_centerX = xKm;
  m_centerY = yKm;
}

ImVec2 MapView::ToScreen(double xKm, double yKm) const {
  return ImVec2(static_cast<float>(m_origin.x + m_size.x / 2 + (xKm - m_centerX) * m_pxPerKm),
                static_cast<float>(m_origin.y + m_size.y / 2 - (yKm - m_centerY) * m_pxPerKm));
}

void MapView::ToWorld(ImVec2 screen, double* xKm, double* yKm) const {
  *xKm = m_centerX + (screen.x - (m_origin.x + m_size.x / 2)) / m_pxPerKm;
  *yKm = m_centerY - (screen.y - (m_origin.y + m_size.y / 2)) / m_pxPerKm;
}

void MapView::SetTerrain(const Terrain& terrain) {
  if (m_texture == 0) {
    GLuint id = 0;
    glGenTextures(1, &id);
    m_texture = id;
  }
  glBindTexture(GL_TEXTURE_2D, m_texture);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, terrain.width, terrain.height, 0, GL_RGBA, GL_UNSIGNED_BYTE,
               terrain.rgba.data());
  m_riverX = terrain.riverX;
  m_riverY = terrain.riverY;
  m_hasTerrain = true;
}

float MapView::TaskRadius() const { return std::clamp(static_cast<float>(m_pxPerKm * 0.0065), 3.5f, 10.0f); }

void MapView::Draw(ImDrawList* dl, const MapScene& scene, std::vector<DrawnMarker>* markers) const {
  const sim::Scenario& sc = *scene.scenario;
  const ImVec2 lo = ToScreen(0, sc.heightKm), hi = ToScreen(sc.widthKm, 0);
  dl->PushClipRect(m_origin, ImVec2(m_origin.x + m_size.x, m_origin.y + m_size.y), true);
  if (m_texture && m_hasTerrain) {
    dl->AddImage(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(m_texture)), lo, hi);
  } else {
    dl->AddRectFilled(lo, hi, IM_COL32(160, 190, 120, 255));
  }
  // The area's border with a light outer halo.
  dl->AddRect(ImVec2(lo.x - 1, lo.y - 1), ImVec2(hi.x + 1, hi.y + 1), IM_COL32(255, 255, 255, 90), 0, 0, 3.0f);
  dl->AddRect(lo, hi, IM_COL32(40, 40, 40, 255), 0, 0, 1.5f);

  const Plan* plan = scene.plan;
  const double t = scene.timeH;
  const float r = TaskRadius();
  const int n = sc.NumTasks();
  const int seg = r < 6 ? 10 : 16;  // circle segments: small markers need fewer
  double minD = 1e300, maxD = -1e300;
  for (const sim::Task& task : sc.tasks) minD = std::min(minD, task.deadlineH), maxD = std::max(maxD, task.deadlineH);

  // Tours. At a glance each UAV shows its current leg and a short trail of its last legs,
  // fading; the whole tour (flown solid, planned dashed) is drawn for the hovered or
  // selected UAV, or for every UAV with the tours toggle. Legs wholly outside the view are
  // skipped.
  if (plan) {
    const sim::Problem& pb = *plan->problem;
    const ImVec2 viewLo(m_origin.x - 4, m_origin.y - 4), viewHi(m_origin.x + m_size.x + 4, m_origin.y + m_size.y + 4);
    for (int robot = 0; robot < plan->timeline->NumRobots(); ++robot) {
      const ImU32 col = colors::Uav(robot);
      const bool whole = scene.showTours || scene.highlightUav == robot;
      const bool dim = scene.highlightUav >= 0 && scene.highlightUav != robot;
      const float width = scene.highlightUav == robot ? 3.0f : 1.8f;
      const std::vector<sim::Leg>& legs = plan->timeline->Legs(robot);
      // The current leg: the first one not yet arrived at time t (legs are in time order).
      const int current = static_cast<int>(
          std::partition_point(legs.begin(), legs.end(), [&](const sim::Leg& l) { return l.arriveH <= t; }) -
          legs.begin());
      const int first = whole ? 0 : std::max(0, current - kTrailLegs);
      const int last = whole ? static_cast<int>(legs.size()) : std::min(current + 1, static_cast<int>(legs.size()));
      for (int k = first; k < last; ++k) {
        const sim::Leg& leg = legs[k];
        // A leg cut by the UAV's loss ends where it fell: nothing is drawn beyond.
        const std::array<double, 2> end = LegEndKm(*plan->timeline, robot, leg);
        const ImVec2 a = ToScreen(pb.X(leg.from), pb.Y(leg.from)), b = ToScreen(end[0], end[1]);
        const double arriveH = std::min(leg.arriveH, leg.cutH);
        if (std::max(a.x, b.x) < viewLo.x || std::min(a.x, b.x) > viewHi.x || std::max(a.y, b.y) < viewLo.y ||
            std::min(a.y, b.y) > viewHi.y) {
          continue;
        }
        // A trail leg fades with its age (legs before the current one); the tour is even.
        const int age = current - k;
        const int alpha = dim ? 60 : (whole || age <= 0) ? 220 : 200 * (kTrailLegs + 1 - age) / (kTrailLegs + 1);
        if (arriveH <= t) {
          dl->AddLine(a, b, WithAlpha(col, alpha), width);
        } else if (leg.departH < t) {
          const float u = static_cast<float>((t - leg.departH) / std::max(1e-12, arriveH - leg.departH));
          const ImVec2 m(a.x + u * (b.x - a.x), a.y + u * (b.y - a.y));
          dl->AddLine(a, m, WithAlpha(col, alpha), width);
          if (scene.showPlanned) AddDashedLine(dl, m, b, WithAlpha(col, dim ? 30 : 110), 1.3f, 7, 5);
        } else if (scene.showPlanned) {
          AddDashedLine(dl, a, b, WithAlpha(col, dim ? 30 : 110), 1.3f, 7, 5);
        }
      }
    }
  }

  // Tasks: those in the view. Where the markers would pile up (many tasks, zoomed out),
  // one marker stands for every task in a cell of the screen, that of the task whose state
  // matters most (assigned, then pending, missed, completed; the earliest deadline among
  // equals), so a frame draws at most one marker per cell.
  const bool aggregate = n > kAggregateAbove;
  const float cellPx = std::max(2.0f * r, 8.0f);
  // Aggregate only: the task drawn in each cell of the canvas (and its 20 px margin), -1 none.
  const int cols = aggregate ? static_cast<int>((m_size.x + 40) / cellPx) + 1 : 0;
  const int rows = aggregate ? static_cast<int>((m_size.y + 40) / cellPx) + 1 : 0;
  std::vector<int> cellTask(static_cast<size_t>(cols) * rows, -1);
  std::vector<int> drawn;
  drawn.reserve(aggregate ? 0 : n);
  const auto stateOf = [&](int i) { return plan ? plan->timeline->TaskStateAt(i + 1, t) : sim::TaskState::kUnvisited; };
  const auto rank = [](sim::TaskState s) {
    switch (s) {
      case sim::TaskState::kAssigned: return 0;
      case sim::TaskState::kUnvisited: return 1;
      case sim::TaskState::kMissed: return 2;
      default: return 3;
    }
  };
  std::vector<sim::TaskState> states;
  if (aggregate) states.resize(n);
  const TaskVisibility visible{t, scene.showUnreported};
  for (int i = 0; i < n; ++i) {
    // Not reported yet (dynamic missions): nobody knows of it; drawn faded on request.
    if (!visible.Visible(sc.tasks[i])) continue;
    const ImVec2 p = ToScreen(sc.tasks[i].x, sc.tasks[i].y);
    if (p.x < m_origin.x - 20 || p.y < m_origin.y - 20 || p.x > m_origin.x + m_size.x + 20 ||
        p.y > m_origin.y + m_size.y + 20) {
      continue;
    }
    if (!aggregate) {
      drawn.push_back(i);
      continue;
    }
    states[i] = stateOf(i);
    const int cx = std::clamp(static_cast<int>((p.x - m_origin.x + 20) / cellPx), 0, cols - 1);
    const int cy = std::clamp(static_cast<int>((p.y - m_origin.y + 20) / cellPx), 0, rows - 1);
    int& j = cellTask[static_cast<size_t>(cy) * cols + cx];
    if (j < 0 || rank(states[i]) < rank(states[j]) ||
        (rank(states[i]) == rank(states[j]) && sc.tasks[i].deadlineH < sc.tasks[j].deadlineH)) {
      j = i;
    }
  }
  for (const int i : cellTask) {
    if (i >= 0) drawn.push_back(i);
  }
  std::sort(drawn.begin(), drawn.end());
  for (const int i : drawn) {
    const sim::Task& task = sc.tasks[i];
    const ImVec2 p = ToScreen(task.x, task.y);
    if (task.releaseH > t) {
      // Shown before its report: a faded disc in its deadline's colour, a dashed ring.
      const ImU32 faded = WithAlpha(colors::Deadline(task.deadlineH, minD, maxD), 70);
      dl->AddCircleFilled(p, r, faded, seg);
      AddDashedCircle(dl, p, r + 1.5f, IM_COL32(40, 40, 40, 150));
      if (scene.selected && (*scene.selected)[i]) dl->AddCircle(p, r + 4.0f, colors::kSelection, 20, 2.5f);
      if (markers) markers->push_back({"task", i, p.x, p.y, faded, "unreported"});
      continue;
    }
    const ImU32 deadline = colors::Deadline(task.deadlineH, minD, maxD);
    const sim::TaskState state = aggregate ? states[i] : stateOf(i);
    const int robot = plan ? plan->timeline->TaskRobot(i + 1) : -1;
    ImU32 centre = deadline;
    if (aggregate) {
      // A square of the cell per marker: four vertices, where a ringed circle takes about
      // fifty (which the GL driver has to process too). Filled in the state's colour
      // (pending and assigned: the deadline's), an assigned one framed in its UAV's.
      const float h = cellPx * 0.42f;
      centre = state == sim::TaskState::kCompleted ? colors::kCompleted
               : state == sim::TaskState::kMissed  ? colors::kMissed
                                                   : deadline;
      dl->AddRectFilled(ImVec2(p.x - h, p.y - h), ImVec2(p.x + h, p.y + h), centre);
      if (state == sim::TaskState::kAssigned && robot >= 0) {
        dl->AddRect(ImVec2(p.x - h - 1, p.y - h - 1), ImVec2(p.x + h + 1, p.y + h + 1), colors::Uav(robot), 0, 0, 1.5f);
      }
    } else {
      switch (state) {
        case sim::TaskState::kUnvisited:
          dl->AddCircleFilled(p, r, deadline, seg);
          dl->AddCircle(p, r, IM_COL32(30, 30, 30, 200), seg, 1.0f);
          break;
        case sim::TaskState::kAssigned:
          dl->AddCircleFilled(p, r, deadline, seg);
          dl->AddCircle(p, r + 2.0f, robot >= 0 ? colors::Uav(robot) : IM_COL32(255, 255, 255, 255), 16, 2.5f);
          break;
        case sim::TaskState::kCompleted:
          centre = colors::kCompleted;
          dl->AddCircleFilled(p, r, colors::kCompleted, seg);
          dl->AddCircle(p, r, deadline, seg, 2.0f);
          break;
        case sim::TaskState::kMissed: {
          centre = colors::kMissed;
          dl->AddCircleFilled(p, r, colors::kMissed, seg);
          const float c = r * 0.75f;
          dl->AddLine(ImVec2(p.x - c, p.y - c), ImVec2(p.x + c, p.y + c), colors::kMissedCross, 2.0f);
          dl->AddLine(ImVec2(p.x - c, p.y + c), ImVec2(p.x + c, p.y - c), colors::kMissedCross, 2.0f);
          centre = colors::kMissedCross;  // the cross covers the centre pixel
          break;
        }
      }
    }
    if (scene.selected && (*scene.selected)[i]) dl->AddCircle(p, r + 4.0f, colors::kSelection, 20, 2.5f);
    if (scene.highlightTask == i) dl->AddCircle(p, r + 7.0f, IM_COL32(255, 255, 255, 255), 24, 2.5f);
    if (markers) markers->push_back({"task", i, p.x, p.y, centre, StateName(state)});
  }

  // UAVs: arrows along their heading.
  if (plan) {
    const float s = std::clamp(r * 1.9f, 7.0f, 16.0f);
    for (int robot = 0; robot < plan->timeline->NumRobots(); ++robot) {
      const UavState u = UavStateAt(*plan, robot, t);
      const ImVec2 p = ToScreen(u.x, u.y);
      // Screen y points down: negate the heading's y.
      const float c = std::cos(static_cast<float>(u.headingRad)), sn = -std::sin(static_cast<float>(u.headingRad));
      auto rot = [&](float fx, float fy) { return ImVec2(p.x + fx * c - fy * sn, p.y + fx * sn + fy * c); };
      const ImVec2 tip = rot(s, 0), left = rot(-0.6f * s, 0.65f * s), back = rot(-0.25f * s, 0),
                   right = rot(-0.6f * s, -0.65f * s);
      const ImU32 col = u.lost ? IM_COL32(120, 120, 120, 255) : colors::Uav(robot);
      dl->AddTriangleFilled(tip, left, back, col);
      dl->AddTriangleFilled(tip, back, right, col);
      dl->AddCircleFilled(p, 0.32f * s, col, 12);
      dl->AddPolyline(std::vector<ImVec2>{tip, left, back, right}.data(), 4, IM_COL32(20, 20, 20, 230),
                      ImDrawFlags_Closed, 1.2f);
      if (u.lost) {  // crossed out where it fell
        const float x = 0.8f * s;
        dl->AddLine(ImVec2(p.x - x, p.y - x), ImVec2(p.x + x, p.y + x), colors::kMissedCross, 2.5f);
        dl->AddLine(ImVec2(p.x - x, p.y + x), ImVec2(p.x + x, p.y - x), colors::kMissedCross, 2.5f);
      }
      if (scene.highlightUav == robot) dl->AddCircle(p, s + 4, IM_COL32(255, 255, 255, 255), 24, 2.0f);
      if (markers) {
        markers->push_back({"uav", robot, p.x, p.y, u.lost ? colors::kMissedCross : col,
                            u.lost ? "lost" : u.flying ? "flying" : "landed"});
      }
    }
  }

  // The depot, on top: a red square with a white rim and a cross.
  {
    const ImVec2 p = ToScreen(sc.depotX, sc.depotY);
    const float h = std::clamp(r * 1.6f, 6.0f, 13.0f);
    dl->AddRectFilled(ImVec2(p.x - h - 2, p.y - h - 2), ImVec2(p.x + h + 2, p.y + h + 2), colors::kDepotRim, 2.0f);
    dl->AddRectFilled(ImVec2(p.x - h, p.y - h), ImVec2(p.x + h, p.y + h), colors::kDepot, 1.5f);
    dl->AddLine(ImVec2(p.x - h * 0.6f, p.y - h * 0.6f), ImVec2(p.x - h * 0.6f, p.y + h * 0.6f), colors::kDepotRim, 2);
    dl->AddLine(ImVec2(p.x + h * 0.6f, p.y - h * 0.6f), ImVec2(p.x + h * 0.6f, p.y + h * 0.6f), colors::kDepotRim, 2);
    dl->AddLine(ImVec2(p.x - h * 0.6f, p.y), ImVec2(p.x + h * 0.6f, p.y), colors::kDepotRim, 2);
    if (scene.depotSelected) dl->AddRect(ImVec2(p.x - h - 5, p.y - h - 5), ImVec2(p.x + h + 5, p.y + h + 5),
                                         colors::kSelection, 2.0f, 0, 2.5f);
    // The centre of the "H" is white; the red shows beside it.
    if (markers) markers->push_back({"depot", 0, p.x - h * 0.3f, p.y - h * 0.4f, colors::kDepot, ""});
  }

  // Scale bar, bottom left.
  {
    static const double kSteps[] = {0.01, 0.02, 0.05, 0.1, 0.2, 0.25, 0.5, 1, 2, 5, 10, 20, 50, 100, 200, 500};
    double km = kSteps[0];
    for (double s : kSteps) {
      if (s * m_pxPerKm <= 160) km = s;
    }
    const float len = static_cast<float>(km * m_pxPerKm);
    const ImVec2 a(FrameMin().x + 16, FrameMax().y - 40);
    dl->AddRectFilled(ImVec2(a.x - 6, a.y - 20), ImVec2(a.x + len + 8, a.y + 10), IM_COL32(255, 255, 255, 190), 4);
    dl->AddLine(a, ImVec2(a.x + len, a.y), IM_COL32(20, 20, 20, 255), 3);
    dl->AddLine(ImVec2(a.x, a.y - 6), ImVec2(a.x, a.y + 4), IM_COL32(20, 20, 20, 255), 2);
    dl->AddLine(ImVec2(a.x + len, a.y - 6), ImVec2(a.x + len, a.y + 4), IM_COL32(20, 20, 20, 255), 2);
    char buf[32];
    if (km < 1) std::snprintf(buf, sizeof buf, "%g m", km * 1000);
    else std::snprintf(buf, sizeof buf, "%g km", km);
    dl->AddText(ImVec2(a.x + 2, a.y - 19), IM_COL32(20, 20, 20, 255), buf);
  }

  // Legend, top right: the deadline ramp and the state glyphs.
  {
    const float w = 190, h = 112;
    const ImVec2 a(FrameMax().x - w - 12, FrameMin().y + 12);
    dl->AddRectFilled(a, ImVec2(a.x + w, a.y + h), IM_COL32(255, 255, 255, 205), 5);
    dl->AddText(ImVec2(a.x + 8, a.y + 5), IM_COL32(20, 20, 20, 255), "Deadline (h)");
    const float bx = a.x + 10, by = a.y + 24, bw = w - 20;
    for (int i = 0; i < 48; ++i) {
      const double u = minD + (maxD - minD) * (i + 0.5) / 48;
      dl->AddRectFilled(ImVec2(bx + bw * i / 48, by), ImVec2(bx + bw * (i + 1) / 48 + 0.5f, by + 10),
                        colors::Deadline(u, minD, maxD));
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", n ? minD : 0.0);
    dl->AddText(ImVec2(bx, by + 12), IM_COL32(20, 20, 20, 255), buf);
    std::snprintf(buf, sizeof buf, "%.2f", n ? maxD : 0.0);
    dl->AddText(ImVec2(bx + bw - ImGui::CalcTextSize(buf).x, by + 12), IM_COL32(20, 20, 20, 255), buf);
    const float gy = by + 40;
    const ImU32 mid = colors::Deadline(0.5, 0, 1);
    dl->AddCircleFilled(ImVec2(bx + 6, gy), 5, mid);
    dl->AddText(ImVec2(bx + 15, gy - 8), IM_COL32(20, 20, 20, 255), "pending");
    dl->AddCircleFilled(ImVec2(bx + 96, gy), 5, mid);
    dl->AddCircle(ImVec2(bx + 96, gy), 7, IM_COL32(30, 120, 255, 255), 16, 2);
    dl->AddText(ImVec2(bx + 107, gy - 8), IM_COL32(20, 20, 20, 255), "assigned");
    dl->AddCircleFilled(ImVec2(bx + 6, gy + 22), 5, colors::kCompleted);
    dl->AddCircle(ImVec2(bx + 6, gy + 22), 5, mid, 16, 2);
    dl->AddText(ImVec2(bx + 15, gy + 14), IM_COL32(20, 20, 20, 255), "completed");
    dl->AddCircleFilled(ImVec2(bx + 96, gy + 22), 5, colors::kMissed);
    dl->AddLine(ImVec2(bx + 92, gy + 18), ImVec2(bx + 100, gy + 26), colors::kMissedCross, 2);
    dl->AddLine(ImVec2(bx + 92, gy + 26), ImVec2(bx + 100, gy + 18), colors::kMissedCross, 2);
    dl->AddText(ImVec2(bx + 107, gy + 14), IM_COL32(20, 20, 20, 255), "missed");
  }
  dl->PopClipRect();
}

std::array<double, 2> LegEndKm(const sim::Timeline& timeline, int robot, const sim::Leg& leg) {
  const sim::Problem& p = timeline.problem();
  if (!(leg.cutH < leg.arriveH)) return {p.X(leg.to), p.Y(leg.to)};
  const sim::RobotPosition fell = timeline.PositionAt(robot, leg.cutH);
  return {fell.x, fell.y};
}

int MapView::TaskAt(const sim::Scenario& scenario, ImVec2 screen, float radiusPx, const TaskVisibility& shown) const {
  int best = -1;
  float bestD = radiusPx * radiusPx;
  for (int i = 0; i < scenario.NumTasks(); ++i) {
    if (!shown.Visible(scenario.tasks[i])) continue;
    const ImVec2 p = ToScreen(scenario.tasks[i].x, scenario.tasks[i].y);
    const float d = (p.x - screen.x) * (p.x - screen.x) + (p.y - screen.y) * (p.y - screen.y);
    if (d <= bestD) bestD = d, best = i;
  }
  return best;
}

bool MapView::DepotAt(const sim::Scenario& scenario, ImVec2 screen, float radiusPx) const {
  const ImVec2 p = ToScreen(scenario.depotX, scenario.depotY);
  return std::fabs(p.x - screen.x) <= radiusPx && std::fabs(p.y - screen.y) <= radiusPx;
}

int MapView::UavAt(const Plan& plan, double tH, ImVec2 screen, float radiusPx) const {
  int best = -1;
  float bestD = radiusPx * radiusPx;
  for (int robot = 0; robot < plan.timeline->NumRobots(); ++robot) {
    const UavState u = UavStateAt(plan, robot, tH);
    const ImVec2 p = ToScreen(u.x, u.y);
    const float d = (p.x - screen.x) * (p.x - screen.x) + (p.y - screen.y) * (p.y - screen.y);
    if (d <= bestD) bestD = d, best = robot;
  }
  return best;
}

}  // namespace mrta::studio

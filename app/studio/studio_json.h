// The studio's state as JSON, for whoever looks at it from outside: the desktop's
// screenshot sidecar (--screenshot OUT.png writes OUT.png.json) and the web page's
// window.mrta.state() and window.mrta.view(). UI thread, after a frame.
#pragma once

#include <string>

namespace mrta::studio {

class Studio;

/// What the last frame drew where: the display, the view, every depot, task and UAV
/// marker with its screen position, colour and state (when the model records markers),
/// the plan, and any error message.
std::string SidecarJson(const Studio& studio);

/// What is on screen: {"scenario", "tasks", "robots", "policy", "time" (h), "completed",
/// "cost", "distance" (km; the whole mission of the plan shown), "decisions":
/// [[robot, node], ...] (the plan's, as `mrta eval --trace` writes them), and what is
/// going on: "frame" (frames begun), "planning", "comparing", "plan_ms", "at" (counts at the playback time), "error" (the
/// problem popup), "message" (the status line), "revision", "training" (steps and
/// epochs of the run the training tab shows). No plan shown: policy "",
/// no decisions.
std::string StateJson(const Studio& studio);

}  // namespace mrta::studio
